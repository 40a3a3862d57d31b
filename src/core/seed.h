// Seeds derived from a run's seed and the ids of what is drawn, independent of the order of the work.
#ifndef DLPPF_SRC_CORE_SEED_H_
#define DLPPF_SRC_CORE_SEED_H_

#include <cstdint>
#include <initializer_list>

namespace dlppf {

// splitmix64 (Steele et al., "Fast splittable pseudorandom number generators", OOPSLA 2014) of the
// running hash combined with one more value.
inline uint64_t MixSeed(uint64_t h, uint64_t v) {
  uint64_t z = h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The one seed scheme: the run's seed mixed (MixSeed) with what is drawn and the ids of the draw, in
// order. A stream's seeds depend on its ids only, so work can be split and reordered freely.
inline uint64_t SeedOf(uint64_t seed, std::initializer_list<uint64_t> ids) {
  for (uint64_t v : ids) seed = MixSeed(seed, v);
  return seed;
}

// The state of the sensor model's per-row noise streams (xoshiro256+ words, src/sim/sensors.cc): the
// splitmix64 step at index `i` of a stream started at `state`. A generator's seeding, not a seed scheme;
// kept as it is so that the rendered images (and the detector trained on them) stay the same.
inline uint64_t SplitMix64At(uint64_t state, uint64_t i) {
  uint64_t z = state + 0x9E3779B97F4A7C15ULL * (i + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_SEED_H_
