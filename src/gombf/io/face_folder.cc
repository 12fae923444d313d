#include "gombf/io/face_folder.h"

#include <algorithm>

#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"

namespace gombf {

FaceFolderListing ListFaceFolder(const std::filesystem::path& root) {
  CheckReadableFolder(root, "face folder");
  FaceFolderListing listing;
  listing.root = root;
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(
           root, std::filesystem::directory_options::follow_directory_symlink))
    if (entry.is_regular_file() && HasImageExtension(entry.path())) images.push_back(entry.path());
  const auto key = [&root](const std::filesystem::path& path) {
    return path.lexically_relative(root).generic_string();
  };
  std::sort(images.begin(), images.end(), [&key](const auto& a, const auto& b) { return key(a) < key(b); });
  for (const auto& image : images) {
    auto pts = image;
    pts.replace_extension(".pts");
    if (std::filesystem::is_regular_file(pts))
      listing.faces.push_back({image, pts});
    else
      listing.images_without_pts.push_back(image);
  }
  return listing;
}

std::vector<AnnotatedFace> LoadFaceAnnotations(const FaceFolderListing& listing) {
  std::vector<AnnotatedFace> faces;
  faces.reserve(listing.faces.size());
  for (const auto& entry : listing.faces) faces.push_back({entry.image, ReadPts(entry.pts)});
  return faces;
}

}  // namespace gombf
