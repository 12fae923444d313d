#include "gombf/render/overlay.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <string>

#include "gombf/core/error.h"
#include "gombf/render/face_renderer.h"

namespace gombf {

namespace {

constexpr int kShift = 4;  // OpenCV drawing with 4 fractional bits: sub-pixel positions
constexpr double kScale = 1 << kShift;

cv::Point SubPixel(double x, double y) {
  return cv::Point(static_cast<int>(std::lround(x * kScale)), static_cast<int>(std::lround(y * kScale)));
}

}  // namespace

void DrawLandmarks(cv::Mat& image, const Landmarks2D& landmarks_px, const LandmarkStyle& style) {
  GOMBF_CHECK(!image.empty(), "draw landmarks: empty image");
  GOMBF_CHECK(style.radius_px > 0, "draw landmarks: radius {} must be positive", style.radius_px);
  const int radius = std::max(1, static_cast<int>(std::lround(style.radius_px * kScale)));
  for (int i = 0; i < kNumLandmarks; ++i) {
    const double x = landmarks_px(0, i), y = landmarks_px(1, i);
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    cv::circle(image, SubPixel(x, y), radius, style.color, cv::FILLED, cv::LINE_AA, kShift);
    if (style.draw_indices)
      cv::putText(image, std::to_string(i + 1), cv::Point(int(x + style.radius_px + 1), int(y - style.radius_px - 1)),
                  cv::FONT_HERSHEY_SIMPLEX, style.font_scale, style.index_color, 1, cv::LINE_AA);
  }
}

FaceWireframe FaceWireframe::Build(const FaceModel& model, double spacing_cm) {
  GOMBF_CHECK(spacing_cm > 0 && std::isfinite(spacing_cm), "face wireframe: spacing {} cm must be positive",
              spacing_cm);
  const int V = model.num_vertices();
  std::vector<FacePartKind> kinds = VertexPartKinds(model);
  const std::vector<uint8_t> area = FaceAreaVertices(model);
  for (int v = 0; v < V; ++v)
    if (!area[v]) kinds[v] = FacePartKind::kOther;
  // Graph of the face area's edges, lengths on the neutral mesh.
  std::vector<std::vector<std::pair<int, float>>> neighbours(V);
  std::vector<int> face_triangles;
  for (int t = 0; t < model.num_triangles(); ++t) {
    const Eigen::Vector3i tri = model.triangles.col(t);
    if (kinds[tri[0]] != FacePartKind::kFace || kinds[tri[1]] != FacePartKind::kFace ||
        kinds[tri[2]] != FacePartKind::kFace)
      continue;
    face_triangles.push_back(t);
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3];
      const float length = (model.neutral_vertices.col(a) - model.neutral_vertices.col(b)).norm();
      neighbours[a].emplace_back(b, length);
      neighbours[b].emplace_back(a, length);
    }
  }
  // Seeds in vertex order; each grows a Dijkstra ball of radius spacing_cm that claims the vertices it
  // reaches first or more closely. Deterministic.
  std::vector<float> distance(V, std::numeric_limits<float>::infinity());
  std::vector<int> owner(V, -1);
  std::vector<int> seeds;
  using Item = std::pair<float, int>;
  const float radius = static_cast<float>(spacing_cm);
  for (int seed = 0; seed < V; ++seed) {
    if (kinds[seed] != FacePartKind::kFace || neighbours[seed].empty() || distance[seed] <= radius) continue;
    const int cluster = static_cast<int>(seeds.size());
    seeds.push_back(seed);
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    distance[seed] = 0;
    owner[seed] = cluster;
    queue.emplace(0.0f, seed);
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > distance[v] || owner[v] != cluster) continue;
      for (const auto& [u, length] : neighbours[v]) {
        const float next = d + length;
        if (next <= radius && next < distance[u]) {
          distance[u] = next;
          owner[u] = cluster;
          queue.emplace(next, u);
        }
      }
    }
  }
  FaceWireframe wireframe;
  wireframe.vertex_ids_ = seeds;
  std::map<std::array<int, 3>, int> seen;
  std::vector<Eigen::Vector3i> kept;
  for (const int t : face_triangles) {
    const Eigen::Vector3i c(owner[model.triangles(0, t)], owner[model.triangles(1, t)], owner[model.triangles(2, t)]);
    if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    std::array<int, 3> key = {c[0], c[1], c[2]};
    std::sort(key.begin(), key.end());
    if (seen.emplace(key, static_cast<int>(kept.size())).second) kept.push_back(c);
  }
  wireframe.triangles_.resize(3, static_cast<Eigen::Index>(kept.size()));
  for (size_t i = 0; i < kept.size(); ++i) wireframe.triangles_.col(i) = kept[i];
  std::map<std::pair<int, int>, int> edge_index;
  for (int t = 0; t < static_cast<int>(kept.size()); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = kept[t][k], b = kept[t][(k + 1) % 3];
      const auto key = std::minmax(a, b);
      const auto [it, inserted] = edge_index.emplace(key, static_cast<int>(wireframe.edges_.size()));
      if (inserted) {
        wireframe.edges_.push_back({key.first, key.second});
        wireframe.edge_triangles_.push_back({t, -1});
      } else if (wireframe.edge_triangles_[it->second][1] < 0) {
        wireframe.edge_triangles_[it->second][1] = t;
      }
    }
  return wireframe;
}

void FaceWireframe::Draw(cv::Mat& image, const Eigen::Matrix3Xf& vertices_in_cam, const PinholeCamera& camera,
                         const WireframeStyle& style) const {
  GOMBF_CHECK(!image.empty(), "draw wireframe: empty image");
  GOMBF_CHECK(!vertex_ids_.empty(), "draw wireframe: the wireframe is empty (not built)");
  GOMBF_CHECK(vertices_in_cam.cols() > *std::max_element(vertex_ids_.begin(), vertex_ids_.end()),
              "draw wireframe: {} vertices given, the wireframe needs the model's", vertices_in_cam.cols());
  const size_t n = vertex_ids_.size();
  std::vector<Eigen::Vector2d> projected(n);
  std::vector<Eigen::Vector3f> points(n);
  std::vector<uint8_t> usable(n);
  for (size_t i = 0; i < n; ++i) {
    points[i] = vertices_in_cam.col(vertex_ids_[i]);
    usable[i] = points[i].z() > 1e-3f;
    projected[i] = usable[i] ? camera.Project(Eigen::Vector3d(points[i].cast<double>())) : Eigen::Vector2d::Zero();
  }
  std::vector<uint8_t> front(triangles_.cols(), 1);
  if (style.cull_back_faces)
    for (Eigen::Index t = 0; t < triangles_.cols(); ++t) {
      const Eigen::Vector2d &a = projected[triangles_(0, t)], &b = projected[triangles_(1, t)],
                            &c = projected[triangles_(2, t)];
      // y points down: counter-clockwise as seen by the camera is a negative cross product here.
      front[t] = ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) < 0;
    }
  const int line_type = style.antialiased ? cv::LINE_AA : cv::LINE_8;
  for (size_t e = 0; e < edges_.size(); ++e) {
    const auto [a, b] = edges_[e];
    if (!usable[a] || !usable[b]) continue;
    const auto [t0, t1] = edge_triangles_[e];
    if (!front[t0] && (t1 < 0 || !front[t1])) continue;
    if (style.depth) {
      const Eigen::Vector3f middle = 0.5f * (points[a] + points[b]);
      const Eigen::Vector2d pixel = camera.Project(Eigen::Vector3d(middle.cast<double>()));
      const int x = static_cast<int>(std::lround(pixel.x())), y = static_cast<int>(std::lround(pixel.y()));
      if (x >= 0 && y >= 0 && x < style.depth->depth_cm.cols && y < style.depth->depth_cm.rows &&
          middle.z() > style.depth->depth_cm.at<float>(y, x) + style.depth_tolerance_cm)
        continue;
    }
    cv::line(image, SubPixel(projected[a].x(), projected[a].y()), SubPixel(projected[b].x(), projected[b].y()),
             style.color, style.thickness, line_type, kShift);
  }
}

void BlendRender(cv::Mat& image, const RenderTarget& render, double opacity) {
  GOMBF_CHECK(image.type() == CV_8UC3 && render.color.type() == CV_8UC3 && image.size() == render.color.size() &&
                  render.coverage.size() == image.size(),
              "blend render: image {}x{} and render {}x{} must both be 8-bit BGR of one size", image.cols, image.rows,
              render.color.cols, render.color.rows);
  GOMBF_CHECK(opacity >= 0 && opacity <= 1, "blend render: opacity {} must lie in [0, 1]", opacity);
  const int weight_scale = static_cast<int>(std::lround(opacity * 256));
  for (int y = 0; y < image.rows; ++y) {
    auto* out = image.ptr<cv::Vec3b>(y);
    const auto* in = render.color.ptr<cv::Vec3b>(y);
    const auto* coverage = render.coverage.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      const int w = (coverage[x] * weight_scale + 127) / 255;  // 0..256
      if (w == 0) continue;
      for (int c = 0; c < 3; ++c) out[x][c] = static_cast<uint8_t>((out[x][c] * (256 - w) + in[x][c] * w + 128) >> 8);
    }
  }
}

cv::Mat ContactSheet(const std::vector<cv::Mat>& images, const std::vector<std::string>& captions, int columns,
                     int cell_width, int cell_height) {
  GOMBF_CHECK(!images.empty(), "contact sheet: no images");
  GOMBF_CHECK(columns > 0 && cell_width > 0 && cell_height > 0, "contact sheet: bad layout {} columns of {}x{}",
              columns, cell_width, cell_height);
  GOMBF_CHECK(captions.empty() || captions.size() == images.size(), "contact sheet: {} captions for {} images",
              captions.size(), images.size());
  const int caption_height = captions.empty() ? 0 : 18;
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  cv::Mat sheet(rows * (cell_height + caption_height), columns * cell_width, CV_8UC3, cv::Scalar::all(24));
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat image = images[i];
    GOMBF_CHECK(!image.empty(), "contact sheet: image {} is empty", i);
    if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
    const double scale = std::min(double(cell_width) / image.cols, double(cell_height) / image.rows);
    const cv::Size size(std::max(1, int(image.cols * scale)), std::max(1, int(image.rows * scale)));
    cv::Mat scaled;
    cv::resize(image, scaled, size, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    const int column = static_cast<int>(i) % columns, row = static_cast<int>(i) / columns;
    const int x = column * cell_width + (cell_width - size.width) / 2;
    const int y = row * (cell_height + caption_height) + (cell_height - size.height) / 2;
    scaled.copyTo(sheet(cv::Rect(x, y, size.width, size.height)));
    if (!captions.empty())
      cv::putText(sheet, captions[i],
                  cv::Point(column * cell_width + 4, row * (cell_height + caption_height) + cell_height + 13),
                  cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  return sheet;
}

}  // namespace gombf
