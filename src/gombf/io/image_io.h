// Reading and writing images with errors that say what went wrong (OpenCV's imread just returns an
// empty matrix). Used by every layer that touches image files.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>

namespace gombf {

enum class ImageColor { kBgr, kGray, kUnchanged };

// Fails naming the file when it is missing, is not a regular file, cannot be decoded, decodes to an
// empty image, or is a truncated JPEG or PNG ("<file>: truncated JPEG (...)"): OpenCV decodes a JPEG cut
// short with only a libjpeg warning, the missing rows grey, so the file's structure is checked first (the
// JPEG's markers up to its end-of-image marker, the PNG's chunks up to IEND).
cv::Mat ReadImage(const std::filesystem::path& path, ImageColor color = ImageColor::kBgr);

// Encodes by the extension (.jpg/.jpeg/.png/.bmp/…) and writes atomically; creates missing folders.
// `jpeg_quality` applies to JPEG only.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image, int jpeg_quality = 95);

// True for the extensions gombf treats as images in folders (.jpg, .jpeg, .png, .bmp; any case).
bool HasImageExtension(const std::filesystem::path& path);

}  // namespace gombf
