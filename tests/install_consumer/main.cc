// Uses the installed gombf through find_package: a rotation round-trip through the public headers.
#include <cmath>
#include <cstdio>

#include "gombf/geometry/rotation.h"

int main() {
  const gombf::EulerAngles angles{
      .yaw = 30.0 * M_PI / 180.0, .pitch = -10.0 * M_PI / 180.0, .roll = 5.0 * M_PI / 180.0};
  const gombf::EulerAngles back = gombf::EulerFromRotation(gombf::RotationFromEuler(angles));
  std::printf("yaw=%.1f\n", back.yaw * 180.0 / M_PI);
  return std::abs(back.yaw - angles.yaw) < 1e-9 ? 0 : 1;
}
