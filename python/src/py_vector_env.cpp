// xacktr._xacktr.VectorEnv: N envs stepped together by the runtime's ActorPool (the GIL
// released), EnvPool-style: one call steps every env and returns numpy batches. num_threads counts
// the threads that step the envs, the calling one included (ActorPoolOptions::caller_steps): it
// would only sleep through the step otherwise, and waking a sleeping thread per step costs more
// than its share (docs/BENCHMARKS.md, "Python"). 0 or 1: the calling thread alone.
//
// Observation lifetime: step() has the actor threads write the new observations straight into
// one of two buffers, alternately (reset() copies its observations into one), and returns a
// read-only view of it; that view stays valid through the next step() or reset() and is
// overwritten by the one after (copy it to keep it longer). The buffers live as long as the
// VectorEnv, which every view keeps alive.
// Envs whose episode ended are reset at once: their observation is the next episode's first.
#include <pybind11/stl.h>

#include <numeric>

#include "bindings.h"
#include "xacktr/emu/registry.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::python {
namespace {

class PyVectorEnv {
 public:
  PyVectorEnv(std::string id, int num_envs, int num_threads, std::uint64_t seed, const py::kwargs& preprocess)
      : id_(std::move(id)),
        num_envs_(num_envs),
        threads_(num_threads),
        preprocess_(preprocess_from_kwargs(preprocess)),
        seeds_(seed) {
    if (num_envs < 1 || num_envs > 4096) throw py::value_error("num_envs must be 1..4096");
    if (num_threads < 0 || num_threads > 256) throw py::value_error("num_threads must be 0..256");
    build(seed);
  }

  // New episodes everywhere, seeded as ResetSeeds says.
  py::tuple reset(const py::object& self, const std::optional<std::uint64_t>& seed) {
    const InUse guard(busy_, "this VectorEnv");
    const std::uint64_t run_seed = seeds_.next(seed);
    if (!pristine_ || run_seed != seed_) build(run_seed);
    pristine_ = false;
    std::vector<std::uint8_t>& target = buffers_[next_buffer_];
    next_buffer_ ^= 1U;
    std::copy(pool_->observations().begin(), pool_->observations().end(), target.begin());
    py::dict info;
    info["env_id"] = py::array_t<std::int32_t>(num_envs_, all_ids_.data());
    return py::make_tuple(view(self, target.data()), info);
  }

  py::tuple step(const py::object& self, const py::array& actions) {
    const InUse guard(busy_, "this VectorEnv");
    if (actions.ndim() != 1 || actions.shape(0) != num_envs_) {
      throw py::value_error("actions must be a 1-d array of " + std::to_string(num_envs_) + " integers");
    }
    actions_ = int_array(actions, "actions", 0, num_actions() - 1);
    pristine_ = false;
    std::vector<std::uint8_t>& target = buffers_[next_buffer_];
    next_buffer_ ^= 1U;
    {
      py::gil_scoped_release release;
      pool_->step(actions_, target);
    }
    return py::make_tuple(view(self, target.data()), rewards(), flags(pool_->dones(), pool_->truncated(), false),
                          flags(pool_->dones(), pool_->truncated(), true), step_info());
  }

  [[nodiscard]] int num_envs() const { return num_envs_; }
  [[nodiscard]] int num_actions() const { return static_cast<int>(pool_->spec().action_names.size()); }
  [[nodiscard]] py::tuple observation_shape() const { return frame_shape(pool_->spec().frame); }
  [[nodiscard]] std::vector<std::string> action_meanings() const { return pool_->spec().action_names; }
  [[nodiscard]] std::vector<std::string> milestone_names() const {
    return emu::milestone_names(pool_->spec().milestones);
  }

 private:
  void build(std::uint64_t seed) {
    auto envs = make_envs(id_, num_envs_, preprocess_);
    pool_.reset();  // joins the old actor threads first
    pool_ = std::make_unique<runtime::ActorPool>(
        std::move(envs),
        runtime::ActorPoolOptions{.threads = std::max(threads_ - 1, 0), .seed = seed, .caller_steps = true});
    seed_ = seed;
    pristine_ = true;
    const std::size_t bytes = pool_->observation_bytes() * static_cast<std::size_t>(num_envs_);
    for (auto& b : buffers_) {
      if (b.size() != bytes) b.assign(bytes, 0);  // same env: same size, no reallocation under live views
    }
    actions_.assign(static_cast<std::size_t>(num_envs_), 0);
    all_ids_.resize(static_cast<std::size_t>(num_envs_));
    std::iota(all_ids_.begin(), all_ids_.end(), 0);
  }

  [[nodiscard]] py::array view(const py::object& self, const std::uint8_t* data) const {
    return observation_array(pool_->spec().frame, data, num_envs_, self);
  }
  [[nodiscard]] py::array_t<float> rewards() const {
    py::array_t<float> r(num_envs_);
    std::copy(pool_->rewards().begin(), pool_->rewards().end(), r.mutable_data());
    return r;
  }
  // terminated: done and not by a time limit; truncated: done by one.
  [[nodiscard]] py::array_t<bool> flags(std::span<const std::uint8_t> done, std::span<const std::uint8_t> trunc,
                                        bool want_truncated) const {
    py::array_t<bool> out(num_envs_);
    for (int i = 0; i < num_envs_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      out.mutable_data()[i] = want_truncated ? trunc[u] != 0 : done[u] != 0 && trunc[u] == 0;
    }
    return out;
  }
  // env_id, and for the envs whose episode ended on this step its return and length (0 elsewhere).
  [[nodiscard]] py::dict step_info() { return batch_info(all_ids_, pool_->take_finished_episodes()); }

  std::string id_;
  int num_envs_;
  int threads_;
  emu::PreprocessConfig preprocess_;
  ResetSeeds seeds_;
  std::uint64_t seed_ = 0;  // the pool's run seed
  bool pristine_ = false;   // the pool is as built: no step since
  std::mutex busy_;
  std::unique_ptr<runtime::ActorPool> pool_;
  std::array<std::vector<std::uint8_t>, 2> buffers_;
  unsigned next_buffer_ = 0;
  std::vector<int> actions_;
  std::vector<int> all_ids_;  // 0..num_envs-1: every row of a batch
};

}  // namespace

void add_vector_env(py::module_& m) {
  py::class_<PyVectorEnv>(m, "VectorEnv",
                          "N envs stepped together by num_threads threads, the calling one included (docs/python.md)")
      .def(py::init<std::string, int, int, std::uint64_t, const py::kwargs&>(), py::arg("env_id"), py::arg("num_envs"),
           py::arg("num_threads") = 1, py::arg("seed") = 0)
      .def(
          "reset",
          [](const py::object& self, const std::optional<std::uint64_t>& seed) {
            return self.cast<PyVectorEnv&>().reset(self, seed);
          },
          py::arg("seed") = py::none(), "New episodes in every env; returns (observations, info)")
      .def(
          "step",
          [](const py::object& self, const py::array& actions) {
            return self.cast<PyVectorEnv&>().step(self, actions);
          },
          py::arg("actions"), "Returns (observations, rewards, terminated, truncated, info)")
      .def("action_meanings", &PyVectorEnv::action_meanings)
      .def_property_readonly("num_envs", &PyVectorEnv::num_envs)
      .def_property_readonly("num_actions", &PyVectorEnv::num_actions)
      .def_property_readonly("observation_shape", &PyVectorEnv::observation_shape)
      .def_property_readonly("milestone_names", &PyVectorEnv::milestone_names);
}

}  // namespace xacktr::python
