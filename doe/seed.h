// Seeds and random numbers of the DOE engine. Every random quantity (a run's seed, a Latin
// hypercube) comes from splitmix64, written out here rather than taken from <random>, because
// the standard distributions are implementation-defined: the same study must give the same
// seeds and the same matrix with every compiler and standard library.
#pragma once

#include <cstdint>
#include <string_view>

namespace sprawl::doe {

// Adds the golden-ratio increment of splitmix64 (Steele, Lea, Flood 2014).
constexpr std::uint64_t kSplitMixGamma = 0x9E3779B97F4A7C15ULL;

// The splitmix64 output function: a bijective avalanche mix of a 64-bit state.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Seed of run `run_index` of a study: output number run_index + 1 of a splitmix64 generator
// started at the study seed. It depends on nothing else (not on jobs or scheduling order).
constexpr std::uint64_t run_seed(std::uint64_t study_seed, std::uint64_t run_index) {
  return splitmix64_mix(study_seed + (run_index + 1) * kSplitMixGamma);
}

// A splitmix64 stream.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    state_ += kSplitMixGamma;
    return splitmix64_mix(state_);
  }
  // Uniform in [0, 1) with 53 random bits (the mantissa of a double).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n), n > 0; rejection sampling keeps it unbiased.
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n: the biased low values
    for (;;) {
      const std::uint64_t x = next();
      if (x >= threshold) return x % n;
    }
  }

 private:
  std::uint64_t state_;
};

// FNV-1a 64 of `bytes`, continuing from `h` (the offset basis starts a new hash): the hash of
// study and optimizer specs (doe::study_hash) and of an optimizer point's key (its seed).
inline constexpr std::uint64_t kFnv1a64Basis = 0xCBF29CE484222325ULL;
inline std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnv1a64Basis) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001B3ULL;  // the FNV-1a 64 prime
  }
  return h;
}

}  // namespace sprawl::doe
