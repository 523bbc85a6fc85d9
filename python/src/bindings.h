// The `xacktr._xacktr` extension module (pybind11): one function per part adds its classes.
// Threading: every binding holds the GIL except where it says it releases it (VectorEnv.step,
// AsyncVectorEnv.recv, Policy.act / value), during which it touches no Python object.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "xacktr/emu/preprocess.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::python {

namespace py = pybind11;

void add_env(py::module_& m);
void add_vector_env(py::module_& m);
void add_async_vector_env(py::module_& m);
void add_policy(py::module_& m);
void add_dataset(py::module_& m);

// PreprocessConfig from make()'s keyword arguments (frame_skip, width, height, frame_stack,
// grayscale, max_pool, mask_hud, sticky_action_prob, noop_max, episodic_life,
// max_episode_steps); ValueError naming an unknown key.
[[nodiscard]] emu::PreprocessConfig preprocess_from_kwargs(const py::kwargs& kwargs);
// The same keywords from a config (an explicit `mask` rectangle has no keyword and is left out).
[[nodiscard]] py::dict preprocess_to_kwargs(const emu::PreprocessConfig& config);

// A numpy array of `bytes` shaped like the env's observation ((k, H, W) planar, (H, W, C)
// interleaved), with `batch` > 0 a leading batch axis. With an `owner` it is a read-only view that
// keeps the owner alive; without one (a null handle) a copy.
[[nodiscard]] py::array observation_array(const emu::FrameSpec& spec, const std::uint8_t* bytes, int batch,
                                          py::handle owner);

// (k, H, W) for planar frames, (H, W, C) for interleaved ones: numpy's shape of one observation.
[[nodiscard]] py::tuple frame_shape(const emu::FrameSpec& spec);
// `n` envs `id` under `preprocess` (Error(kInvalidArgument) -> ValueError for a bad id or option).
[[nodiscard]] std::vector<std::unique_ptr<emu::Env>> make_envs(const std::string& id, int n,
                                                               const emu::PreprocessConfig& preprocess);

// A vector env's info dict for a batch of envs: "env_id" (the rows' env ids) and, for each row
// whose episode ended in `episodes`, "episode_return" and "episode_length" (0 elsewhere).
[[nodiscard]] py::dict batch_info(std::span<const int> env_ids, std::span<const runtime::EpisodeRecord> episodes);

// An integer action (a Python int or a numpy integer scalar) in 0..num_actions-1; ValueError
// for anything else (a float, an array, a huge int).
[[nodiscard]] int action_from(const py::handle& action, int num_actions);
// A 1-d integer array as ints, each checked to lie in lo..hi; ValueError naming `what`.
[[nodiscard]] std::vector<int> int_array(const py::array& a, const char* what, long long lo, long long hi);

// The run seed of each reset() of a vector env: reset(seed=s) runs s (env i's k-th episode from
// (s, i, k), as make(seed=s) for env 0); an unseeded reset runs the last explicit seed (the
// constructor's at first) the first time, then seeds derived from (that seed, the number of
// resets since), so repeated resets move on without replaying a neighbouring seed's episodes.
class ResetSeeds {
 public:
  explicit ResetSeeds(std::uint64_t seed) : base_(seed) {}
  [[nodiscard]] std::uint64_t next(const std::optional<std::uint64_t>& seed) {
    if (seed) {
      base_ = *seed;
      resets_ = 0;
    }
    return resets_++ == 0 ? base_ : runtime::episode_seed(base_, -1, resets_ - 1);
  }

 private:
  std::uint64_t base_;
  std::int64_t resets_ = 0;
};

// Guards an object the bindings share with native threads against a second Python thread using
// it at once (the GIL is released while it works): RuntimeError instead of a data race.
class InUse {
 public:
  explicit InUse(std::mutex& m, const char* what) : lock_(m, std::try_to_lock) {
    if (!lock_.owns_lock()) throw std::runtime_error(std::string(what) + " is in use by another thread");
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace xacktr::python
