// xacktr._xacktr.ExpertDataset: the demonstrations of an expert dataset file, decoded lazily: a
// trajectory's observations are made by replaying it (expert/replay.h) when it is asked for.
#include <pybind11/stl.h>

#include "bindings.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/sampler.h"

namespace xacktr::python {
namespace {

class PyDataset {
 public:
  explicit PyDataset(const std::string& path) : path_(path), data_(expert::read_dataset(path)) {}

  [[nodiscard]] std::size_t size() const { return data_.trajectories.size(); }

  // Trajectory i: observations (steps+1, k, H, W) uint8 (the last one follows the last action),
  // actions, rewards (raw), returns (discounted by gamma, restarted at terminal steps),
  // terminated and truncated (how it ended, as Env.step says it), seed and source. Replaying also
  // verifies it.
  [[nodiscard]] py::dict trajectory(py::ssize_t index, double gamma) const {
    const auto n = static_cast<py::ssize_t>(size());
    if (index < 0) index += n;
    if (index < 0 || index >= n)
      throw py::index_error("trajectory " + std::to_string(index) + " of " + std::to_string(n));
    const expert::Trajectory& t = data_.trajectories[static_cast<std::size_t>(index)];
    const auto& spec = data_.meta.observation;
    std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(t.steps() + 1)};
    for (const auto d : observation_shape()) shape.push_back(d.cast<py::ssize_t>());
    py::array_t<std::uint8_t> obs(shape);
    std::uint8_t* out = obs.mutable_data();
    {
      const auto env = expert::make_dataset_env(data_.meta, path_);
      expert::replay_trajectory(*env, data_.meta, t, static_cast<std::size_t>(index), path_,
                                [&](std::size_t i, const emu::Env& e) {
                                  const auto bytes = e.frame().bytes();
                                  std::copy(bytes.begin(), bytes.end(), out + i * spec.bytes());
                                });
    }
    py::dict d;
    d["observations"] = obs;
    d["actions"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(t.steps()),
                                             std::vector<std::int64_t>(t.actions.begin(), t.actions.end()).data());
    d["rewards"] = py::array_t<float>(static_cast<py::ssize_t>(t.steps()), t.rewards.data());
    const std::vector<float> g = expert::discounted_returns(t.rewards, t.flags, gamma);
    d["returns"] = py::array_t<float>(static_cast<py::ssize_t>(g.size()), g.data());
    // As Env.step: terminated = the game ended it; truncated = a time limit did.
    d["terminated"] = t.ended_terminal() && !t.ended_truncated();
    d["truncated"] = t.ended_truncated();
    d["seed"] = t.seed;
    d["source"] = t.source;
    return d;
  }

  [[nodiscard]] py::dict meta() const {
    const auto& m = data_.meta;
    py::dict d;
    d["env_id"] = m.env_name;
    d["content_hash"] = m.content_hash;
    d["num_actions"] = m.num_actions;
    d["observation_shape"] = observation_shape();
    d["preprocess"] = preprocess_to_kwargs(m.preprocess);  // make(**) / VectorEnv(**) keywords
    d["steps"] = data_.total_steps();
    d["trajectories"] = size();
    return d;
  }
  [[nodiscard]] py::tuple observation_shape() const { return frame_shape(data_.meta.observation); }
  [[nodiscard]] std::vector<double> total_rewards() const {
    std::vector<double> r;
    for (const auto& t : data_.trajectories) r.push_back(t.total_reward());
    return r;
  }

 private:
  std::string path_;
  expert::ExpertDataset data_;
};

}  // namespace

void add_dataset(py::module_& m) {
  py::class_<PyDataset>(m, "ExpertDataset", "An expert dataset file (xacktr expert solve / record)")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("__len__", &PyDataset::size)
      .def("trajectory", &PyDataset::trajectory, py::arg("index"), py::arg("gamma") = 0.99)
      .def_property_readonly("meta", &PyDataset::meta)
      .def_property_readonly("total_rewards", &PyDataset::total_rewards);
}

}  // namespace xacktr::python
