// 300VW video folders.
//
//   <video>/vid.avi            the video (full benchmark), or
//   <video>/imgs/NNNNNN.jpg    its frames as images (the shared sample; gombf synth warp-video)
//   <video>/annot/NNNNNN.pts   ground truth, iBUG .pts
//   <video>/landmarks/NNNNNN.pts   gombf's predictions (gombf track writes them; gombf eval reads them)
//
// Frame numbers are 1-based and zero-padded to six digits: frame 000001 is the video's first frame
// (FrameSource index 0). A benchmark root is either one video folder or a folder of them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/io/frame_source.h"

namespace gombf {

inline constexpr char kVideoFileName[] = "vid.avi";
inline constexpr char kFrameImagesFolder[] = "imgs";
inline constexpr char kAnnotationFolder[] = "annot";
inline constexpr char kPredictionFolder[] = "landmarks";

// 7, ".pts" → "000007.pts".
std::string FrameFileName(int64_t frame_number, std::string_view extension);
// "000007.pts" → 7; nullopt unless the stem is all digits (and at least one).
std::optional<int64_t> FrameNumberFromFileName(const std::filesystem::path& file);
// Files in `folder` with that extension and a numeric stem, by frame number. Missing folder: empty.
std::map<int64_t, std::filesystem::path> ListFrameFiles(const std::filesystem::path& folder,
                                                        std::string_view extension);
// Reads every NNNNNN.pts of a folder. Errors name the file.
std::map<int64_t, Landmarks2D> ReadFrameLandmarks(const std::filesystem::path& folder);

struct VideoFolder {
  std::filesystem::path root;
  std::string name;                   // the folder's own name ("001")
  std::filesystem::path video;        // root/vid.avi, or empty
  std::filesystem::path images;       // root/imgs, or empty
  std::filesystem::path annotations;  // root/annot, or empty
  std::filesystem::path predictions;  // root/landmarks, or empty
};

// True when `folder` has vid.avi, imgs/, annot/ or landmarks/.
bool IsVideoFolder(const std::filesystem::path& folder);
VideoFolder OpenVideoFolder(const std::filesystem::path& folder);
// `root` itself when it is a video folder, else its immediate subfolders that are, sorted by name.
// Fails when there are none, naming what was expected.
std::vector<VideoFolder> ListVideoFolders(const std::filesystem::path& root);
// The landmark folder of a video folder: annot/ if it exists, else landmarks/ (a prediction may be
// laid out either way). Fails naming both when neither exists.
std::filesystem::path LandmarkFolder(const VideoFolder& video);

// The frames of a video folder: vid.avi if present, else imgs/. Fails when it has neither.
std::unique_ptr<FrameSource> OpenVideoFolderFrames(const VideoFolder& video);
// The 300VW number of a frame: Frame::number (from the file name for image folders whose names are all
// numbers: imgs/000731.jpg → 731), else index + 1.
int64_t FrameNumber(const Frame& frame);

// Writes <video_out>/landmarks/NNNNNN.pts (atomically; creates the folders).
void WriteFramePrediction(const std::filesystem::path& video_out, int64_t frame_number, const Landmarks2D& points);

}  // namespace gombf
