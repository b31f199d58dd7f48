// The core's random numbers: xoshiro256** (Blackman and Vigna),
// seeded with four 64-bit words that the Python side draws from the job's
// numpy SeedSequence, so a run is a pure function of its seed.
#pragma once

#include <cstdint>

namespace mintet {

class Rng {
 public:
  Rng(uint64_t s0, uint64_t s1, uint64_t s2, uint64_t s3) : s_{s0, s1, s2, s3} {
    if ((s0 | s1 | s2 | s3) == 0) s_[0] = 0x9E3779B97F4A7C15ull;  // the all-zero state is a fixed point
  }

  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1), 53 random bits.
  double random() { return double(next() >> 11) * 0x1.0p-53; }
  // Uniform in [0, k) for k >= 1 (floor(u k), as the reference kernels draw).
  int64_t below(int64_t k) {
    int64_t r = int64_t(random() * double(k));
    return r < k ? r : k - 1;  // u k can round up to k
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace mintet
