// Procedural per-vertex skin albedo for synthetic faces. The ICT model has no texture, so colour is a
// function of the neutral vertex positions, the 68 landmark vertices (which locate lips, brows, nose and
// jaw) and seeded 3D value noise: a skin tone, blotchiness, cheek redness, darker and redder lips, hairy
// brows, optional stubble, freckles and scalp hair. The other parts (eyes, teeth, mouth) keep the
// FacePalette colours (render/face_renderer.h).
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include "gombf/core/random.h"
#include "gombf/model/face_model.h"

namespace gombf {

struct SkinAppearance {
  Eigen::Vector3f skin{0.55f, 0.36f, 0.27f};  // base tone, linear RGB
  Eigen::Vector3f lips{0.45f, 0.17f, 0.16f};
  Eigen::Vector3f hair{0.05f, 0.035f, 0.025f};  // brows, stubble, scalp
  float blotchiness = 0.08f;                    // amplitude of the low-frequency tone noise (relative)
  float cheek_redness = 0.15f;                  // 0..1
  float brow_density = 0.8f;                    // 0..1
  float stubble = 0.0f;                         // 0 (none) .. 1 (dark)
  float freckles = 0.0f;                        // 0 (none) .. 1 (many)
  bool scalp_hair = true;                       // colour the top and back of the head as short hair
  uint64_t noise_seed = 1;

  // A random appearance: tone from very light to very dark, random hair colour, features on or off.
  static SkinAppearance Sample(Rng& rng);
};

// Per-vertex albedo (3×V, linear RGB) for the whole model: skin for the face part, palette colours for
// the rest. Deterministic for a given appearance.
Eigen::Matrix3Xf ProceduralFaceAlbedo(const FaceModel& model, const SkinAppearance& appearance);

// Seeded 3D value noise in [−1, 1] (smooth, period-free), `frequency` in cycles per centimetre.
float ValueNoise3(const Eigen::Vector3f& point, float frequency, uint64_t seed);

}  // namespace gombf
