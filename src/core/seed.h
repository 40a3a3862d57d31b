// Seeds derived from a run's seed and the ids of what is drawn, independent of the order of the work.
#ifndef DLPPF_SRC_CORE_SEED_H_
#define DLPPF_SRC_CORE_SEED_H_

#include <cstdint>

namespace dlppf {

// splitmix64 (Steele et al., "Fast splittable pseudorandom number generators", OOPSLA 2014) of the
// running hash combined with one more value.
inline uint64_t MixSeed(uint64_t h, uint64_t v) {
  uint64_t z = h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_SEED_H_
