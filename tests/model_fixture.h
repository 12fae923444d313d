// The ICT face model for tests of layers above `model`: $GOMBF_MODEL if set, else imported once from
// ../shared/data/ict-facekit into the build tree. Tests that need it skip, naming the missing path.
#pragma once

#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "test_support.h"

namespace gombf::testing {

// nullptr when neither $GOMBF_MODEL nor ../shared/data/ict-facekit is available.
const FaceModel* TestFaceModel();
const LandmarkBasis* TestLandmarkBasis();
std::string TestFaceModelUnavailableReason();

}  // namespace gombf::testing

#define GOMBF_REQUIRE_FACE_MODEL(var)                                                 \
  const ::gombf::FaceModel* var##_ptr = ::gombf::testing::TestFaceModel();            \
  if (!var##_ptr) GTEST_SKIP() << ::gombf::testing::TestFaceModelUnavailableReason(); \
  const ::gombf::FaceModel& var = *var##_ptr
