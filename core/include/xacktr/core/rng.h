// The project's one random number generator: xoshiro256** seeded through splitmix64, with
// distribution functions defined here (not std::*_distribution, whose output differs between
// standard libraries). Same seed -> same sequence on every platform; the state serializes.
// Not thread-safe: one Rng per thread or per environment.
#pragma once

#include <array>
#include <cstdint>

namespace xacktr {

class ByteWriter;
class ByteReader;

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) noexcept { reseed(seed); }

  void reseed(std::uint64_t seed) noexcept {
    for (auto& word : state_) {
      seed += 0x9E3779B97F4A7C15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
      word = z ^ (z >> 31U);
    }
  }

  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17U;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform integer in [0, bound), bound > 0 (Lemire's multiply-shift with rejection: unbiased).
  std::uint64_t uniform_below(std::uint64_t bound) noexcept {
    __uint128_t m = static_cast<__uint128_t>(next_u64()) * bound;
    auto low = static_cast<std::uint64_t>(m);
    if (low < bound) {
      const std::uint64_t threshold = (0 - bound) % bound;
      while (low < threshold) {
        m = static_cast<__uint128_t>(next_u64()) * bound;
        low = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64U);
  }

  // Uniform in [0, 1) with 24 (float) or 53 (double) random bits.
  float uniform_float() noexcept { return static_cast<float>(next_u64() >> 40U) * 0x1.0p-24F; }
  double uniform_double() noexcept { return static_cast<double>(next_u64() >> 11U) * 0x1.0p-53; }

  // Standard normal by the Box-Muller transform (one value per call; deterministic).
  double normal() noexcept;

  [[nodiscard]] const std::array<std::uint64_t, 4>& state() const noexcept { return state_; }
  void set_state(const std::array<std::uint64_t, 4>& state) noexcept { state_ = state; }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << static_cast<unsigned>(k)) | (x >> static_cast<unsigned>(64 - k));
  }
  std::array<std::uint64_t, 4> state_{};
};

// The serialized Rng: its four state words, little-endian u64 (32 bytes). Every snapshot and
// checkpoint that holds an Rng uses this pair.
void put_rng(ByteWriter& out, const Rng& rng);
// Reads what put_rng wrote; throws kBadInput (naming the reader's source and offset) when the bytes
// are truncated or the state is all zero (xoshiro's one invalid state: it would emit zeros forever).
// Returns a fresh Rng so a caller can parse into a temporary and commit later.
[[nodiscard]] Rng get_rng(ByteReader& in);

}  // namespace xacktr
