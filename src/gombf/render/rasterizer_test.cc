#include "gombf/render/rasterizer.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gombf/core/error.h"

namespace gombf {
namespace {

PinholeCamera TestCamera(int width = 200, int height = 160) {
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  camera.focal_length_px = 500;
  camera.cx = width / 2.0;
  camera.cy = height / 2.0;
  return camera;
}

// Camera-frame point that projects to pixel (u, v) at depth z.
Eigen::Vector3f Unproject(const PinholeCamera& camera, double u, double v, double z) {
  return Eigen::Vector3f(float((u - camera.cx) * z / camera.focal_length_px),
                         float((v - camera.cy) * z / camera.focal_length_px), float(z));
}

RenderMesh MeshFrom(const Eigen::Matrix3Xf& positions, const Eigen::Matrix3Xi& triangles,
                    const Eigen::Vector3f& albedo = {0.5f, 0.5f, 0.5f}) {
  RenderMesh mesh;
  mesh.positions_in_cam = positions;
  mesh.triangles = triangles;
  mesh.albedo_rgb = albedo.replicate(1, positions.cols());
  mesh.normals_in_cam = ComputeVertexNormals(positions, triangles);
  return mesh;
}

double CoveredArea(const RenderTarget& target) { return cv::sum(target.coverage)[0] / 255.0; }

// A front-facing triangle (counter-clockwise seen from the camera) given by its pixel corners.
RenderMesh PixelTriangle(const PinholeCamera& camera, const Eigen::Matrix<double, 2, 3>& corners, double z) {
  Eigen::Matrix3Xf positions(3, 3);
  for (int k = 0; k < 3; ++k) positions.col(k) = Unproject(camera, corners(0, k), corners(1, k), z);
  // Seen from the camera with y down, a clockwise image order is counter-clockwise in a y-up view.
  const double cross = (corners(0, 1) - corners(0, 0)) * (corners(1, 2) - corners(1, 0)) -
                       (corners(1, 1) - corners(1, 0)) * (corners(0, 2) - corners(0, 0));
  Eigen::Matrix3Xi triangles(3, 1);
  if (cross < 0)
    triangles << 0, 1, 2;
  else
    triangles << 0, 2, 1;
  return MeshFrom(positions, triangles);
}

TEST(Rasterizer, TriangleCoverageMatchesAnalyticArea) {
  const PinholeCamera camera = TestCamera();
  Eigen::Matrix<double, 2, 3> corners;
  corners << 20.3, 170.8, 61.1,  //
      15.2, 40.7, 141.9;
  const double area = 0.5 * std::abs((corners(0, 1) - corners(0, 0)) * (corners(1, 2) - corners(1, 0)) -
                                     (corners(1, 1) - corners(1, 0)) * (corners(0, 2) - corners(0, 0)));
  for (int ss : {1, 2, 3, 4}) {
    RenderOptions options;
    options.supersampling = ss;
    Rasterizer rasterizer(options);
    RenderTarget target;
    rasterizer.Render(PixelTriangle(camera, corners, 50.0), Lighting::Unlit(), camera, target);
    // Supersampled coverage estimates the area; the error is a fraction of the perimeter (~400 px).
    EXPECT_NEAR(CoveredArea(target), area, 0.01 * area) << "supersampling " << ss;
    // Depth is the plane's z; ids are 0 inside, −1 outside.
    EXPECT_NEAR(target.depth_cm.at<float>(60, 70), 50.0f, 1e-3f);
    EXPECT_EQ(target.TriangleAt(70, 60), 0);
    EXPECT_EQ(target.TriangleAt(190, 150), -1);
    EXPECT_TRUE(std::isinf(target.depth_cm.at<float>(150, 190)));
  }
}

TEST(Rasterizer, BackFacesAreCulledUnlessTwoSided) {
  const PinholeCamera camera = TestCamera();
  Eigen::Matrix<double, 2, 3> corners;
  corners << 20, 150, 40, 20, 30, 140;
  RenderMesh mesh = PixelTriangle(camera, corners, 40.0);
  std::swap(mesh.triangles(1, 0), mesh.triangles(2, 0));  // now it faces away from the camera
  Rasterizer culling;
  RenderTarget target;
  culling.Render(mesh, Lighting::Unlit(), camera, target);
  EXPECT_EQ(CoveredArea(target), 0.0);
  mesh.sidedness = {Sidedness::kTwoSided};
  culling.Render(mesh, Lighting::Unlit(), camera, target);
  EXPECT_GT(CoveredArea(target), 1000.0);
  mesh.sidedness = {Sidedness::kInsideOut};  // seen from its back: drawn
  culling.Render(mesh, Lighting::Unlit(), camera, target);
  EXPECT_GT(CoveredArea(target), 1000.0);
  std::swap(mesh.triangles(1, 0), mesh.triangles(2, 0));  // facing the camera again: inside-out hides it
  culling.Render(mesh, Lighting::Unlit(), camera, target);
  EXPECT_EQ(CoveredArea(target), 0.0);
  std::swap(mesh.triangles(1, 0), mesh.triangles(2, 0));
  mesh.sidedness.clear();
  RenderOptions no_cull;
  no_cull.cull = CullMode::kNone;
  Rasterizer drawing_all(no_cull);
  drawing_all.Render(mesh, Lighting::Unlit(), camera, target);
  EXPECT_GT(CoveredArea(target), 1000.0);
}

// A unit cube centred at `centre`, triangles counter-clockwise seen from outside.
RenderMesh Cube(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& centre, float half) {
  Eigen::Matrix3Xf corners(3, 8);
  for (int i = 0; i < 8; ++i)
    corners.col(i) =
        rotation * Eigen::Vector3f((i & 1) ? half : -half, (i & 2) ? half : -half, (i & 4) ? half : -half) + centre;
  Eigen::Matrix3Xi triangles(3, 12);
  // Faces as quads (outward CCW in a right-handed frame), split in two.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    triangles.col(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    triangles.col(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  return MeshFrom(corners, triangles);
}

TEST(Rasterizer, CubeSilhouetteIsCoveredExactlyOnce) {
  const PinholeCamera camera = TestCamera(240, 200);
  const Eigen::Matrix3f rotation =
      (Eigen::AngleAxisf(0.6f, Eigen::Vector3f::UnitY()) * Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  const RenderMesh cube = Cube(rotation, {0.5f, -0.3f, 30.0f}, 3.0f);
  RenderTarget target;
  Rasterizer rasterizer;
  rasterizer.Render(cube, Lighting::Unlit(), camera, target);
  // The silhouette of a convex solid is the convex hull of its projected corners.
  std::vector<cv::Point2f> projected, hull;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f p = cube.positions_in_cam.col(i);
    projected.emplace_back(float(camera.focal_length_px * p.x() / p.z() + camera.cx),
                           float(camera.focal_length_px * p.y() / p.z() + camera.cy));
  }
  cv::convexHull(projected, hull);
  const double area = cv::contourArea(hull);
  EXPECT_NEAR(CoveredArea(target), area, 0.01 * area);
  // Front faces share edges: no pixel well inside the silhouette may show a gap.
  int interior = 0;
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x)
      if (cv::pointPolygonTest(hull, cv::Point2f(float(x), float(y)), true) > 1.0) {
        ++interior;
        ASSERT_EQ(target.coverage.at<uint8_t>(y, x), 255) << "gap at " << x << "," << y;
        ASSERT_GE(target.TriangleAt(x, y), 0);
      }
  EXPECT_GT(interior, 3000);
}

TEST(Rasterizer, NearerTriangleHidesFartherOneInEitherOrder) {
  const PinholeCamera camera = TestCamera();
  Eigen::Matrix<double, 2, 3> corners;
  corners << 10, 190, 100, 10, 10, 150;
  const RenderMesh near_mesh = PixelTriangle(camera, corners, 30.0);
  const RenderMesh far_mesh = PixelTriangle(camera, corners, 60.0);
  for (bool near_first : {true, false}) {
    RenderMesh both;
    both.positions_in_cam.resize(3, 6);
    both.positions_in_cam << (near_first ? near_mesh : far_mesh).positions_in_cam,
        (near_first ? far_mesh : near_mesh).positions_in_cam;
    both.triangles.resize(3, 2);
    both.triangles.col(0) = near_mesh.triangles.col(0);
    both.triangles.col(1) = near_mesh.triangles.col(0).array() + 3;
    both.albedo_rgb.resize(3, 6);
    both.albedo_rgb.leftCols(3).setConstant(near_first ? 1.0f : 0.0f);
    both.albedo_rgb.rightCols(3).setConstant(near_first ? 0.0f : 1.0f);
    both.normals_in_cam = ComputeVertexNormals(both.positions_in_cam, both.triangles);
    Rasterizer rasterizer;
    RenderTarget target;
    rasterizer.Render(both, Lighting::Unlit(), camera, target);
    const int near_id = near_first ? 0 : 1;
    EXPECT_EQ(target.TriangleAt(100, 50), near_id);
    EXPECT_NEAR(target.depth_cm.at<float>(50, 100), 30.0f, 1e-3f);
    EXPECT_EQ(target.color.at<cv::Vec3b>(50, 100), cv::Vec3b(255, 255, 255));  // the near one is white
  }
}

TEST(Rasterizer, PerspectiveCorrectInterpolation) {
  // A square tilted in depth, albedo red = 1 on its far edge and 0 on its near edge: in the image the
  // colour's midpoint (u = 0.5 in the plane) lies nearer the far edge than the screen midpoint.
  PinholeCamera camera = TestCamera(200, 200);
  Eigen::Matrix3Xf positions(3, 4);
  positions << -2, 2, 2, -2,  //
      -2, -2, 2, 2,           //
      20, 20, 60, 60;
  Eigen::Matrix3Xi triangles(3, 2);
  triangles << 0, 0, 2, 3, 1, 2;
  RenderMesh mesh = MeshFrom(positions, triangles);
  mesh.albedo_rgb.setZero();
  mesh.albedo_rgb.row(0) << 0, 0, 1, 1;
  RenderOptions options;
  options.cull = CullMode::kNone;
  Rasterizer rasterizer(options);
  RenderTarget target;
  rasterizer.Render(mesh, Lighting::Unlit(), camera, target);
  // Along the image's vertical centre line, find where the (linear) red crosses 0.5 and compare with
  // the projection of the plane's midpoint (0, 0, 40).
  const double expected_v = camera.cy;
  double crossing = -1;
  for (int y = 1; y < camera.height; ++y) {
    const float a = LinearFromSrgbByte(target.color.at<cv::Vec3b>(y - 1, 100)[2]);
    const float b = LinearFromSrgbByte(target.color.at<cv::Vec3b>(y, 100)[2]);
    if (target.Covered(100, y - 1) && target.Covered(100, y) && a < 0.5f && b >= 0.5f)
      crossing = y - 1 + (0.5f - a) / (b - a);
  }
  EXPECT_NEAR(crossing, expected_v, 0.6);
  // Affine (wrong) interpolation would put it at the middle of the projected square's rows instead.
  const double top = camera.cy - camera.focal_length_px * 2 / 20.0,
               bottom = camera.cy + camera.focal_length_px * 2 / 60.0;
  EXPECT_GT(std::abs(crossing - 0.5 * (top + bottom)), 10.0);
}

TEST(Rasterizer, DeterministicAndThreadCountIndependent) {
  const PinholeCamera camera = TestCamera(320, 240);
  RenderMesh mesh;
  // Many overlapping cubes, shaded with Phong: exercises ties, bins and shading.
  Eigen::Matrix3Xf positions(3, 0);
  Eigen::Matrix3Xi triangles(3, 0);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix3f rotation =
        Eigen::AngleAxisf(0.3f * i, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
    const RenderMesh cube = Cube(rotation, {float(i % 5) - 2.0f, float(i / 5) - 1.5f, 20.0f + i % 3}, 1.2f);
    const Eigen::Index offset = positions.cols();
    positions.conservativeResize(3, offset + 8);
    positions.rightCols(8) = cube.positions_in_cam;
    triangles.conservativeResize(3, triangles.cols() + 12);
    triangles.rightCols(12) = cube.triangles.array() + int(offset);
  }
  mesh = MeshFrom(positions, triangles, {0.8f, 0.5f, 0.3f});
  PhongLight light;
  light.direction_to_light = Eigen::Vector3f(0.3f, -0.5f, -1.0f).normalized();
  std::vector<cv::Mat> images;
  for (int threads : {1, 2, 2}) {
    RenderOptions options;
    options.threads = threads;
    Rasterizer rasterizer(options);
    RenderTarget target;
    rasterizer.Render(mesh, Lighting::Phong(light), camera, target);
    images.push_back(target.color.clone());
    images.push_back(target.triangle_id.clone());
  }
  for (int i = 2; i < 6; ++i) {
    cv::Mat difference;
    cv::compare(images[i], images[i % 2], difference, cv::CMP_NE);
    EXPECT_EQ(cv::countNonZero(difference.reshape(1)), 0) << "render " << i / 2;
  }
}

TEST(Rasterizer, CompositesOverBackground) {
  const PinholeCamera camera = TestCamera();
  Eigen::Matrix<double, 2, 3> corners;
  corners << 20, 150, 40, 20, 30, 140;
  RenderTarget target;
  target.color = cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar(10, 200, 30));
  Rasterizer rasterizer;
  rasterizer.Render(PixelTriangle(camera, corners, 40.0), Lighting::Unlit(), camera, target);
  EXPECT_EQ(target.color.at<cv::Vec3b>(150, 190), cv::Vec3b(10, 200, 30));
  const cv::Vec3b inside = target.color.at<cv::Vec3b>(50, 50);
  EXPECT_EQ(inside[0], inside[1]);  // grey albedo, unlit
}

TEST(Rasterizer, RejectsBadInput) {
  RenderOptions options;
  options.supersampling = 5;
  EXPECT_THROW(Rasterizer{options}, Error);
  RenderMesh mesh;
  mesh.positions_in_cam = Eigen::Matrix3Xf::Zero(3, 3);
  mesh.triangles = Eigen::Matrix3Xi(3, 1);
  mesh.triangles << 0, 1, 3;
  mesh.albedo_rgb = Eigen::Matrix3Xf::Zero(3, 3);
  mesh.normals_in_cam = Eigen::Matrix3Xf::Zero(3, 3);
  Rasterizer rasterizer;
  RenderTarget target;
  try {
    rasterizer.Render(mesh, Lighting::Unlit(), TestCamera(), target);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gombf
