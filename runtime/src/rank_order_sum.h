// The one summation order of every communicator (communicator.h): element i of the result is
// ((part0[i] + part1[i]) + part2[i]) + ..., parts in rank order, so the thread group and MPI give
// the same bits. Private to runtime/src.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace xacktr::runtime::detail {

// out[i] = sum over parts in order of part[i]; every part has out.size() elements. `out` may be
// one of the parts' storage only if that part is parts[0].
inline void sum_in_rank_order(std::span<const std::span<const float>> parts, std::span<float> out) {
  if (parts.empty()) return;
  if (out.data() != parts[0].data()) std::copy(parts[0].begin(), parts[0].end(), out.begin());
  for (std::size_t r = 1; r < parts.size(); ++r) {
    const std::span<const float> part = parts[r];
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += part[i];
  }
}

// A float span as the bytes a transport moves.
inline std::span<const std::uint8_t> bytes_of(std::span<const float> values) {
  return {reinterpret_cast<const std::uint8_t*>(values.data()), values.size_bytes()};
}

}  // namespace xacktr::runtime::detail
