// 300-W style face folders: each image (.jpg/.jpeg/.png/.bmp) with its iBUG .pts beside it under the
// same stem (face.jpg + face.pts), in any folder depth. Used for HELEN, AFW, LFPW, iBUG, … crops.
#pragma once

#include <filesystem>
#include <vector>

#include "gombf/core/landmarks.h"

namespace gombf {

struct FaceFolderEntry {
  std::filesystem::path image;
  std::filesystem::path pts;
};

struct FaceFolderListing {
  std::filesystem::path root;
  // Sorted by the image path relative to `root` (generic form, byte order), so every machine lists
  // the same faces in the same order.
  std::vector<FaceFolderEntry> faces;
  std::vector<std::filesystem::path> images_without_pts;  // sorted likewise
};

// Walks `root` recursively. Fails when it is not a folder. A .pts without an image is ignored.
FaceFolderListing ListFaceFolder(const std::filesystem::path& root);

struct AnnotatedFace {
  std::filesystem::path image;
  Landmarks2D landmarks_px;  // raw .pts values (see io/pts.h for the pixel origin)
};

// Reads the .pts of every listed face (not the images). Errors name the .pts file.
std::vector<AnnotatedFace> LoadFaceAnnotations(const FaceFolderListing& listing);

}  // namespace gombf
