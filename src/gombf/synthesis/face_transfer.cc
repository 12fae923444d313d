#include "gombf/synthesis/face_transfer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <unordered_map>

#include "gombf/core/error.h"
#include "gombf/render/scene_spec.h"
#include "gombf/render/shading.h"

namespace gombf {

namespace {

Eigen::Vector3f SampleLinear(const cv::Mat& photo, double x, double y) {
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, photo.cols - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, photo.rows - 1);
  const int x1 = std::min(x0 + 1, photo.cols - 1), y1 = std::min(y0 + 1, photo.rows - 1);
  const float fx = static_cast<float>(std::clamp(x - x0, 0.0, 1.0)),
              fy = static_cast<float>(std::clamp(y - y0, 0.0, 1.0));
  auto at = [&](int xx, int yy) {
    const cv::Vec3b c = photo.at<cv::Vec3b>(yy, xx);
    return Eigen::Vector3f(LinearFromSrgbByte(c[2]), LinearFromSrgbByte(c[1]), LinearFromSrgbByte(c[0]));
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
}

float Luminance(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

}  // namespace

cv::Mat PiecewiseAffineWarp(const cv::Mat& image, const std::vector<cv::Point2f>& from,
                            const std::vector<cv::Point2f>& to) {
  GOMBF_CHECK(!image.empty(), "warp: empty image");
  GOMBF_CHECK(from.size() == to.size(), "warp: {} source points for {} target points", from.size(), to.size());
  const int W = image.cols, H = image.rows;
  std::vector<cv::Point2f> source, target;
  // The border stays where it is.
  for (int i = 0; i <= 4; ++i) {
    const float fx = (W - 1) * i / 4.0f, fy = (H - 1) * i / 4.0f;
    for (const cv::Point2f p :
         {cv::Point2f(fx, 0), cv::Point2f(fx, float(H - 1)), cv::Point2f(0, fy), cv::Point2f(float(W - 1), fy)}) {
      source.push_back(p);
      target.push_back(p);
    }
  }
  auto inside = [&](const cv::Point2f& p) { return p.x > 1 && p.y > 1 && p.x < W - 2 && p.y < H - 2; };
  for (size_t i = 0; i < from.size(); ++i)
    if (inside(from[i]) && inside(to[i])) {
      source.push_back(from[i]);
      target.push_back(to[i]);
    }
  cv::Subdiv2D subdivision(cv::Rect(0, 0, W, H));
  std::map<std::pair<float, float>, int> index_of;
  for (size_t i = 0; i < target.size(); ++i) {
    const auto key = std::make_pair(target[i].x, target[i].y);
    if (index_of.count(key)) continue;
    bool too_close = false;  // Subdiv2D merges near-duplicates; skip them so indices stay exact
    for (const auto& [other, j] : index_of)
      if (std::abs(other.first - key.first) < 0.5f && std::abs(other.second - key.second) < 0.5f) too_close = true;
    if (too_close) continue;
    subdivision.insert(target[i]);
    index_of[key] = static_cast<int>(i);
  }
  std::vector<cv::Vec6f> triangles;
  subdivision.getTriangleList(triangles);
  cv::Mat triangle_of(H, W, CV_32S, cv::Scalar(0));
  std::vector<cv::Mat> affine;  // target → source, per triangle
  for (const cv::Vec6f& t : triangles) {
    int ids[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const auto it = index_of.find({t[2 * k], t[2 * k + 1]});
      if (it == index_of.end())
        ok = false;
      else
        ids[k] = it->second;
    }
    if (!ok) continue;  // a triangle with one of Subdiv2D's virtual outer vertices
    const cv::Point2f dst[3] = {target[ids[0]], target[ids[1]], target[ids[2]]};
    const cv::Point2f src[3] = {source[ids[0]], source[ids[1]], source[ids[2]]};
    const float area = (dst[1].x - dst[0].x) * (dst[2].y - dst[0].y) - (dst[1].y - dst[0].y) * (dst[2].x - dst[0].x);
    if (std::abs(area) < 1e-3f) continue;
    affine.push_back(cv::getAffineTransform(dst, src));
    const cv::Point polygon[3] = {cv::Point(cvRound(dst[0].x * 16), cvRound(dst[0].y * 16)),
                                  cv::Point(cvRound(dst[1].x * 16), cvRound(dst[1].y * 16)),
                                  cv::Point(cvRound(dst[2].x * 16), cvRound(dst[2].y * 16))};
    cv::fillConvexPoly(triangle_of, polygon, 3, cv::Scalar(static_cast<int>(affine.size())), cv::LINE_8, 4);
  }
  cv::Mat map_x(H, W, CV_32F), map_y(H, W, CV_32F);
  for (int y = 0; y < H; ++y) {
    const int32_t* ids = triangle_of.ptr<int32_t>(y);
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      if (ids[x] == 0) {
        mx[x] = float(x);
        my[x] = float(y);
        continue;
      }
      const cv::Mat& A = affine[ids[x] - 1];
      mx[x] = float(A.at<double>(0, 0) * x + A.at<double>(0, 1) * y + A.at<double>(0, 2));
      my[x] = float(A.at<double>(1, 0) * x + A.at<double>(1, 1) * y + A.at<double>(1, 2));
    }
  }
  cv::Mat warped;
  cv::remap(image, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
  return warped;
}

FaceTransfer::FaceTransfer(const FaceModel& model, const LandmarkBasis& basis) : model_(model), basis_(basis) {
  area_vertices_ = FaceAreaVertices(model);
  area_triangles_ = FaceAreaTriangles(model, area_vertices_);
  const int V = model.num_vertices();
  neighbours_.assign(V, {});
  for (int t = 0; t < model.num_triangles(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = model.triangles(k, t), b = model.triangles((k + 1) % 3, t);
      neighbours_[a].push_back(b);
      neighbours_[b].push_back(a);
    }
  for (auto& list : neighbours_) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  // Mirror partners through the plane x = x(face centre), found on a hash grid of 0.5 cm cells.
  const float centre_x = static_cast<float>(FaceCentreInModel(model).x());
  constexpr float kCell = 0.5f;
  auto cell_of = [](const Eigen::Vector3f& p) {
    return std::array<int, 3>{int(std::floor(p.x() / kCell)), int(std::floor(p.y() / kCell)),
                              int(std::floor(p.z() / kCell))};
  };
  std::map<std::array<int, 3>, std::vector<int>> grid;
  for (int v = 0; v < V; ++v)
    if (area_vertices_[v]) grid[cell_of(model.neutral_vertices.col(v))].push_back(v);
  mirror_.assign(V, -1);
  for (int v = 0; v < V; ++v) {
    if (!area_vertices_[v]) continue;
    Eigen::Vector3f p = model.neutral_vertices.col(v);
    p.x() = 2 * centre_x - p.x();
    const auto c = cell_of(p);
    float best = kCell * kCell;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (const int u : it->second) {
            const float d = (model.neutral_vertices.col(u) - p).squaredNorm();
            if (d < best) {
              best = d;
              mirror_[v] = u;
            }
          }
        }
  }
  // Forehead points for the warp: 3.5 cm above brow landmarks, snapped to the nearest area vertex.
  for (const int brow : {17, 19, 21, 22, 24, 26}) {
    const Eigen::Vector3f target =
        model.neutral_vertices.col(model.landmark_vertex_ids[brow]) + Eigen::Vector3f(0, 3.5f, 0);
    int best_vertex = -1;
    float best = std::numeric_limits<float>::infinity();
    for (int v = 0; v < V; ++v) {
      if (!area_vertices_[v]) continue;
      const Eigen::Vector3f d = model.neutral_vertices.col(v) - target;
      const float score = d.head<2>().squaredNorm() - 0.01f * model.neutral_vertices(2, v);  // prefer the front
      if (score < best) {
        best = score;
        best_vertex = v;
      }
    }
    if (best_vertex >= 0) forehead_vertices_.push_back(best_vertex);
  }
}

Eigen::Matrix3Xf FaceTransfer::SampleColours(FaceRenderer& renderer, const cv::Mat& photo, const FaceState& state,
                                             const PinholeCamera& camera, std::vector<uint8_t>* visible_out) const {
  GOMBF_CHECK(photo.type() == CV_8UC3 && photo.cols == camera.width && photo.rows == camera.height,
              "face transfer: the photo ({}x{}) must be 8-bit BGR of the camera's size {}x{}", photo.cols, photo.rows,
              camera.width, camera.height);
  FaceRenderRequest request = RenderRequestFor(state);
  request.triangle_mask = &area_triangles_;
  RenderTarget target;
  renderer.Render(request, Lighting::Unlit(), camera, target);
  const RenderMesh& mesh = renderer.mesh();
  const std::vector<FacePartKind>& kinds = renderer.vertex_parts();
  const int V = model_.num_vertices();
  Eigen::Matrix3Xf colours = renderer.default_albedo();
  std::vector<uint8_t> visible(V, 0), known(V, 0);
  std::vector<uint8_t> drawn(V, 0);
  for (int t = 0; t < model_.num_triangles(); ++t)
    if (area_triangles_[t])
      for (int k = 0; k < 3; ++k) drawn[model_.triangles(k, t)] = 1;
  double skin_luminance = 0;
  int skin_count = 0;
  for (int v = 0; v < V; ++v) {
    if (!drawn[v]) continue;
    const Eigen::Vector3f p = mesh.positions_in_cam.col(v);
    if (p.z() <= 0) continue;
    if (mesh.normals_in_cam.col(v).dot(p.normalized()) > -0.05f) continue;  // faces away from the camera
    const Eigen::Vector2d pixel = camera.Project(Eigen::Vector3d(p.cast<double>()));
    const int x = static_cast<int>(std::lround(pixel.x())), y = static_cast<int>(std::lround(pixel.y()));
    if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) continue;
    if (std::abs(target.depth_cm.at<float>(y, x) - p.z()) > 0.35f) continue;
    colours.col(v) = SampleLinear(photo, pixel.x(), pixel.y());
    visible[v] = known[v] = 1;
    if (kinds[v] == FacePartKind::kFace) {
      skin_luminance += Luminance(colours.col(v));
      ++skin_count;
    }
  }
  // Hidden face vertices: the mirror partner's colour when it was seen.
  for (int v = 0; v < V; ++v)
    if (drawn[v] && !known[v] && kinds[v] == FacePartKind::kFace && mirror_[v] >= 0 && visible[mirror_[v]]) {
      colours.col(v) = colours.col(mirror_[v]);
      known[v] = 1;
    }
  // The rest of the face: the nearest known vertex along the mesh (breadth-first, in vertex order).
  std::deque<int> queue;
  for (int v = 0; v < V; ++v)
    if (known[v] && kinds[v] == FacePartKind::kFace) queue.push_back(v);
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (const int u : neighbours_[v])
      if (!known[u] && kinds[u] == FacePartKind::kFace) {
        colours.col(u) = colours.col(v);
        known[u] = 1;
        queue.push_back(u);
      }
  }
  // Unseen eyes and mouth interior: palette colours at the photo's brightness.
  const float palette_luminance = Luminance(FacePalette{}.skin);
  const float brightness =
      skin_count > 0 ? std::clamp(float(skin_luminance / skin_count) / palette_luminance, 0.2f, 2.0f) : 1.0f;
  for (int v = 0; v < V; ++v)
    if (!known[v] && kinds[v] != FacePartKind::kFace)
      colours.col(v) = (renderer.default_albedo().col(v) * brightness).cwiseMin(1.0f);
  if (visible_out) *visible_out = std::move(visible);
  return colours;
}

std::vector<cv::Point2f> FaceTransfer::DriverPoints(FaceRenderer& renderer, const FaceState& state,
                                                    const PinholeCamera& camera) const {
  FaceRenderRequest request = RenderRequestFor(state);
  const RenderMesh& mesh = renderer.Pose(request);
  std::vector<cv::Point2f> points;
  auto add = [&](int v) {
    const Eigen::Vector3f p = mesh.positions_in_cam.col(v);
    if (p.z() <= 0) return;
    const Eigen::Vector2d q = camera.Project(Eigen::Vector3d(p.cast<double>()));
    points.emplace_back(float(q.x()), float(q.y()));
  };
  // Fixed vertices (no contour re-selection): the warp needs the same physical points before and after.
  for (const int v : model_.landmark_vertex_ids) add(v);
  for (const int v : forehead_vertices_) add(v);
  return points;
}

cv::Mat FaceTransfer::Transfer(FaceRenderer& renderer, const cv::Mat& photo, const FaceState& source,
                               const FaceState& target, const PinholeCamera& camera) const {
  const Eigen::Matrix3Xf colours = SampleColours(renderer, photo, source, camera);
  const std::vector<cv::Point2f> from = DriverPoints(renderer, source, camera);
  const std::vector<cv::Point2f> to = DriverPoints(renderer, target, camera);
  GOMBF_CHECK(from.size() == to.size(), "face transfer: the face passes behind the camera");
  const cv::Mat background = PiecewiseAffineWarp(photo, from, to);
  FaceRenderRequest request = RenderRequestFor(target);
  request.albedo = &colours;
  request.triangle_mask = &area_triangles_;
  RenderTarget render;
  render.color = background.clone();
  renderer.Render(request, Lighting::Unlit(), camera, render);
  // Feather the face's outline over a few pixels so the seam does not show.
  cv::Mat alpha;
  const int feather = std::max(2, camera.width / 150);
  cv::erode(render.coverage, alpha,
            cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * feather + 1, 2 * feather + 1)));
  cv::GaussianBlur(alpha, alpha, cv::Size(0, 0), feather);
  cv::Mat out = background.clone();
  for (int y = 0; y < out.rows; ++y) {
    auto* o = out.ptr<cv::Vec3b>(y);
    const auto* r = render.color.ptr<cv::Vec3b>(y);
    const auto* a = alpha.ptr<uint8_t>(y);
    for (int x = 0; x < out.cols; ++x)
      for (int c = 0; c < 3; ++c) o[x][c] = static_cast<uint8_t>((r[x][c] * a[x] + o[x][c] * (255 - a[x]) + 127) / 255);
  }
  return out;
}

}  // namespace gombf
