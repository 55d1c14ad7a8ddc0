#pragma once
// A small, portable pseudo-random generator for the sensor and simulator.
//
// std::normal_distribution and friends are implementation-defined, so the same
// seed would give different numbers with libstdc++ and libc++. The simulator
// promises byte-identical datasets for a seed, so it draws from SplitMix64
// (Steele, Lea, Flood 2014) and turns the bits into uniform and normal numbers
// itself (Box-Muller). Streams are derived from (seed, stream ids) by hashing,
// so every 2D scan can have its own generator and the result does not depend
// on how the work is split over threads.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace rescuemap {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}

  // A generator for a sub-stream: same (seed, a, b, c) -> same numbers.
  static Rng derived(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
    std::uint64_t h = mix(seed ^ 0x243f6a8885a308d3ULL);
    h = mix(h ^ (a + 0x13198a2e03707344ULL));
    h = mix(h ^ (b + 0xa4093822299f31d0ULL));
    h = mix(h ^ (c + 0x082efa98ec4e6c89ULL));
    return Rng(h);
  }

  std::uint64_t next_u64() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix(state_);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool bernoulli(double p) { return uniform() < p; }
  // Standard normal by Box-Muller (one of the pair; simplicity over speed).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

}  // namespace rescuemap
