#include "gombf/io/video_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>

#include "gombf/core/error.h"
#include "gombf/io/pts.h"

namespace gombf {

std::string FrameFileName(int64_t frame_number, std::string_view extension) {
  GOMBF_CHECK(frame_number >= 0, "frame number must be non-negative, got {}", frame_number);
  return fmt::format("{:06d}{}", frame_number, extension);
}

std::optional<int64_t> FrameNumberFromFileName(const std::filesystem::path& file) {
  const std::string stem = file.stem().string();
  if (stem.empty() || stem.size() > 12 ||
      !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  int64_t number = 0;
  std::from_chars(stem.data(), stem.data() + stem.size(), number);
  return number;
}

std::map<int64_t, std::filesystem::path> ListFrameFiles(const std::filesystem::path& folder,
                                                        std::string_view extension) {
  std::map<int64_t, std::filesystem::path> files;
  if (!std::filesystem::is_directory(folder)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file() || entry.path().extension() != extension) continue;
    const auto number = FrameNumberFromFileName(entry.path());
    if (!number) continue;
    const auto [it, inserted] = files.emplace(*number, entry.path());
    // 12.pts and 000012.pts would both be frame 12: refuse rather than pick one silently.
    GOMBF_CHECK(inserted, "{}: two files for frame {}: {} and {}", folder.string(), *number,
                it->second.filename().string(), entry.path().filename().string());
  }
  return files;
}

std::map<int64_t, Landmarks2D> ReadFrameLandmarks(const std::filesystem::path& folder) {
  std::map<int64_t, Landmarks2D> landmarks;
  for (const auto& [number, file] : ListFrameFiles(folder, ".pts")) landmarks.emplace(number, ReadPts(file));
  return landmarks;
}

bool IsVideoFolder(const std::filesystem::path& folder) {
  return std::filesystem::is_regular_file(folder / kVideoFileName) ||
         std::filesystem::is_directory(folder / kFrameImagesFolder) ||
         std::filesystem::is_directory(folder / kAnnotationFolder) ||
         std::filesystem::is_directory(folder / kPredictionFolder);
}

VideoFolder OpenVideoFolder(const std::filesystem::path& folder) {
  GOMBF_CHECK(std::filesystem::is_directory(folder), "{}: video folder does not exist or is not a folder",
              folder.string());
  GOMBF_CHECK(IsVideoFolder(folder), "{}: not a 300VW video folder (expected {}, {}/, {}/ or {}/ inside)",
              folder.string(), kVideoFileName, kFrameImagesFolder, kAnnotationFolder, kPredictionFolder);
  VideoFolder video;
  video.root = folder;
  video.name = folder.lexically_normal().filename().string();
  if (video.name.empty()) video.name = folder.lexically_normal().parent_path().filename().string();
  if (std::filesystem::is_regular_file(folder / kVideoFileName)) video.video = folder / kVideoFileName;
  if (std::filesystem::is_directory(folder / kFrameImagesFolder)) video.images = folder / kFrameImagesFolder;
  if (std::filesystem::is_directory(folder / kAnnotationFolder)) video.annotations = folder / kAnnotationFolder;
  if (std::filesystem::is_directory(folder / kPredictionFolder)) video.predictions = folder / kPredictionFolder;
  return video;
}

std::vector<VideoFolder> ListVideoFolders(const std::filesystem::path& root) {
  GOMBF_CHECK(std::filesystem::is_directory(root), "{}: folder does not exist or is not a folder", root.string());
  if (IsVideoFolder(root)) return {OpenVideoFolder(root)};
  std::vector<std::filesystem::path> folders;
  for (const auto& entry : std::filesystem::directory_iterator(root))
    if (entry.is_directory() && IsVideoFolder(entry.path())) folders.push_back(entry.path());
  std::sort(folders.begin(), folders.end(),
            [](const auto& a, const auto& b) { return a.filename().string() < b.filename().string(); });
  GOMBF_CHECK(!folders.empty(), "{}: no 300VW video folders: expected {}, {}/, {}/ or {}/ in it or in its subfolders",
              root.string(), kVideoFileName, kFrameImagesFolder, kAnnotationFolder, kPredictionFolder);
  std::vector<VideoFolder> videos;
  for (const auto& folder : folders) videos.push_back(OpenVideoFolder(folder));
  return videos;
}

std::filesystem::path LandmarkFolder(const VideoFolder& video) {
  if (!video.annotations.empty()) return video.annotations;
  if (!video.predictions.empty()) return video.predictions;
  Fail("{}: no landmark folder (expected {}/ or {}/)", video.root.string(), kAnnotationFolder, kPredictionFolder);
}

std::unique_ptr<FrameSource> OpenVideoFolderFrames(const VideoFolder& video) {
  if (!video.video.empty()) return OpenVideoFile(video.video);
  if (!video.images.empty()) return OpenImageFolder(video.images);
  Fail("{}: no frames (expected {} or {}/)", video.root.string(), kVideoFileName, kFrameImagesFolder);
}

int64_t FrameNumber(const Frame& frame) {
  if (frame.number > 0) return frame.number;
  if (!frame.file.empty())
    if (const auto number = FrameNumberFromFileName(frame.file)) return *number;
  return frame.index + 1;
}

void WriteFramePrediction(const std::filesystem::path& video_out, int64_t frame_number, const Landmarks2D& points) {
  WritePts(video_out / kPredictionFolder / FrameFileName(frame_number, ".pts"), points);
}

}  // namespace gombf
