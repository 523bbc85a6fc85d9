// Private: runs two independent pieces of work, the second on a short-lived std::thread when
// `parallel`, else one after the other on the calling thread. The split itself never depends on
// `parallel`, so results are bit-identical either way. An exception from either piece is rethrown
// on the calling thread after both finished.
#pragma once

#include <exception>
#include <thread>
#include <utility>

namespace xacktr::kfac::detail {

template <typename First, typename Second>
void run_two_way(bool parallel, First&& first, Second&& second) {
  if (!parallel) {
    first();
    second();
    return;
  }
  std::exception_ptr second_error;
  std::thread helper([&] {
    try {
      second();
    } catch (...) {
      second_error = std::current_exception();
    }
  });
  std::exception_ptr first_error;
  try {
    first();
  } catch (...) {
    first_error = std::current_exception();
  }
  helper.join();  // publishes second_error and the helper's writes to this thread
  if (first_error) std::rethrow_exception(first_error);
  if (second_error) std::rethrow_exception(second_error);
}

}  // namespace xacktr::kfac::detail
