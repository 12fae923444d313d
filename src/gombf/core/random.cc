#include "gombf/core/random.h"

#include <cmath>

namespace gombf {

namespace {
uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
}  // namespace

uint64_t SeedForItem(uint64_t seed, uint64_t stream, uint64_t item) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ stream) ^ item);
}

double UniformDouble(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double UniformDouble(Rng& rng, double low, double high) { return low + (high - low) * UniformDouble(rng); }

double StandardNormal(Rng& rng) {
  double u1 = UniformDouble(rng);
  while (u1 <= 0.0) u1 = UniformDouble(rng);
  const double u2 = UniformDouble(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

int UniformInt(Rng& rng, int low, int high) {
  const uint64_t span = static_cast<uint64_t>(high - low) + 1;
  return low + static_cast<int>(rng() % span);
}

}  // namespace gombf
