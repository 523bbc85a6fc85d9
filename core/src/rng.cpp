#include "xacktr/core/rng.h"

#include <cmath>
#include <numbers>

#include "xacktr/core/binary_io.h"

namespace xacktr {

double Rng::normal() noexcept {
  double u1 = uniform_double();
  while (u1 <= 0.0) u1 = uniform_double();
  const double u2 = uniform_double();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

void put_rng(ByteWriter& out, const Rng& rng) {
  for (const auto word : rng.state()) out.put(word);
}

Rng get_rng(ByteReader& in) {
  const std::size_t at = in.position();
  std::array<std::uint64_t, 4> state{};
  for (auto& word : state) word = in.get<std::uint64_t>();
  if (state == std::array<std::uint64_t, 4>{}) {
    throw_bad_input(in.source(), "at byte " + std::to_string(at) + ": random generator state is all zero");
  }
  Rng rng;
  rng.set_state(state);
  return rng;
}

}  // namespace xacktr
