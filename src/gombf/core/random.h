// Seeded randomness. Every random choice in gombf takes a seed; work split over threads derives one
// stream per item (not per thread) with SeedForItem, so results do not depend on the thread count.
#pragma once

#include <cstdint>
#include <random>

namespace gombf {

using Rng = std::mt19937_64;

// splitmix64 of (seed, stream, item): independent, reproducible sub-seeds.
uint64_t SeedForItem(uint64_t seed, uint64_t stream, uint64_t item = 0);

// Portable samplers (std::normal_distribution's algorithm is not fixed by the standard; ours is).
double UniformDouble(Rng& rng);                           // [0, 1)
double UniformDouble(Rng& rng, double low, double high);  // [low, high)
double StandardNormal(Rng& rng);                          // Box-Muller
int UniformInt(Rng& rng, int low, int high);              // inclusive both ends

}  // namespace gombf
