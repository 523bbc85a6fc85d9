// xacktr._xacktr.Env: one environment with the Gymnasium calling convention.
#include <pybind11/stl.h>

#include "bindings.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::python {
namespace {

// Episode k after reset(seed=s) starts from runtime::episode_seed(s, 0, k): seeding once gives a
// reproducible sequence of episodes, as Gymnasium's reset(seed=...) does.
class PyEnv {
 public:
  PyEnv(const std::string& id, std::uint64_t seed, bool raw, const py::kwargs& preprocess) {
    auto core = emu::make_env(id);
    if (raw && !preprocess.empty()) throw py::value_error("raw=True takes no preprocessing options");
    env_ = raw ? std::move(core) : emu::make_preprocessed(std::move(core), preprocess_from_kwargs(preprocess));
    seed_ = seed;
  }

  py::tuple reset(const std::optional<std::uint64_t>& seed) {
    if (seed) {
      seed_ = *seed;
      episode_ = 0;
    } else if (started_) {
      ++episode_;
    }
    started_ = true;
    env_->reset(runtime::episode_seed(seed_, 0, episode_));
    needs_reset_ = false;
    return py::make_tuple(observation(), info());
  }

  py::tuple step(const py::handle& action) {
    if (!started_ || needs_reset_)
      throw py::value_error("step() after the episode ended or before reset(): call reset()");
    const emu::StepResult r = env_->step(action_from(action, num_actions()));
    needs_reset_ = r.terminal;
    py::dict i = info();
    i["life_lost"] = r.life_lost;
    return py::make_tuple(observation(), r.reward, r.terminal && !r.truncated, r.terminal && r.truncated, i);
  }

  [[nodiscard]] py::array render() const {
    const emu::FrameView f = emu::innermost(*env_).frame();
    return copy_of(f);
  }
  [[nodiscard]] py::bytes snapshot() const {
    const auto s = env_->snapshot();
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  void restore(const py::bytes& blob) {
    const std::string_view view = blob;
    env_->restore({reinterpret_cast<const std::uint8_t*>(view.data()), view.size()});
    started_ = true;
    needs_reset_ = false;
  }
  [[nodiscard]] std::vector<std::string> action_meanings() const { return env_->spec().action_names; }
  [[nodiscard]] int num_actions() const { return static_cast<int>(env_->spec().action_names.size()); }
  [[nodiscard]] py::tuple observation_shape() const { return frame_shape(env_->spec().frame); }
  [[nodiscard]] std::string id() const { return emu::innermost(*env_).spec().name; }
  [[nodiscard]] std::uint64_t content_hash() const { return env_->content_hash(); }
  [[nodiscard]] std::vector<std::string> info_names() const { return env_->spec().info_names; }
  [[nodiscard]] std::vector<std::string> milestone_names() const {
    return emu::milestone_names(env_->spec().milestones);
  }

 private:
  [[nodiscard]] static py::array copy_of(const emu::FrameView& f) {
    return observation_array(f.spec, f.data, 0, py::handle());  // no owner: a copy
  }
  [[nodiscard]] py::array observation() const { return copy_of(env_->frame()); }
  [[nodiscard]] py::dict info() const {
    py::dict d;
    const auto names = env_->spec().info_names;
    const auto values = env_->info();
    for (std::size_t k = 0; k < names.size() && k < values.size(); ++k) d[py::str(names[k])] = values[k];
    if (!env_->spec().milestones.empty()) {
      d["milestones"] = emu::milestone_names(env_->spec().milestones, emu::reached_milestones(*env_));
    }
    return d;
  }

  std::unique_ptr<emu::Env> env_;
  std::uint64_t seed_ = 0;
  std::int64_t episode_ = 0;
  bool started_ = false;
  bool needs_reset_ = false;
};

}  // namespace

void add_env(py::module_& m) {
  py::class_<PyEnv>(m, "Env", "One environment (use xacktr.make)")
      .def(py::init<const std::string&, std::uint64_t, bool, const py::kwargs&>(), py::arg("env_id"),
           py::arg("seed") = 0, py::arg("raw") = false)
      .def("reset", &PyEnv::reset, py::arg("seed") = py::none(), "Starts an episode; returns (observation, info)")
      .def("step", &PyEnv::step, py::arg("action"), "Returns (observation, reward, terminated, truncated, info)")
      .def("render", &PyEnv::render, "The core's RGB frame, (height, width, 3) uint8")
      .def("snapshot", &PyEnv::snapshot, "The complete state as bytes")
      .def("restore", &PyEnv::restore, py::arg("snapshot"), "Restores a snapshot() of an env of the same game")
      .def("action_meanings", &PyEnv::action_meanings)
      .def_property_readonly("num_actions", &PyEnv::num_actions)
      .def_property_readonly("observation_shape", &PyEnv::observation_shape)
      .def_property_readonly("id", &PyEnv::id)
      .def_property_readonly("content_hash", &PyEnv::content_hash)
      .def_property_readonly("info_names", &PyEnv::info_names)
      .def_property_readonly("milestone_names", &PyEnv::milestone_names);
}

}  // namespace xacktr::python
