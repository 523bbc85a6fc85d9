// xacktr._xacktr.Policy: a trained network (a run folder or a model folder, runtime/run_model.h)
// acting on batches of observations from Python.
#include <pybind11/stl.h>

#include "bindings.h"
#include "xacktr/core/rng.h"
#include "xacktr/nn/losses.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/run_model.h"

namespace xacktr::python {
namespace {

class PyPolicy {
 public:
  PyPolicy(const std::string& dir, std::uint64_t seed, int threads)
      : model_(runtime::load_run_model(dir)), net_(model_.architecture), rng_(seed) {
    net_.set_params(model_.params);
    net_.set_threads(threads);
  }

  // Sampled (or greedy) actions for a batch of observations shaped (B, k, H, W) uint8.
  py::array_t<std::int32_t> act(const py::array& obs, bool greedy) {
    const InUse guard(busy_, "this Policy");
    const int batch = forward(obs);
    py::array_t<std::int32_t> actions(batch);
    std::span<std::int32_t> out(actions.mutable_data(), static_cast<std::size_t>(batch));
    if (greedy) {
      nn::greedy_actions<float>(ws_->logits(), out);
    } else {
      nn::sample_actions<float>(ws_->logits(), rng_, out);
    }
    return actions;
  }

  py::array_t<float> value(const py::array& obs) {
    const InUse guard(busy_, "this Policy");
    const int batch = forward(obs);
    py::array_t<float> values(batch);
    const auto v = ws_->values();
    std::copy(v.begin(), v.end(), values.mutable_data());
    return values;
  }

  [[nodiscard]] std::string env_id() const { return model_.config.env; }
  [[nodiscard]] int num_actions() const { return model_.architecture.num_actions; }
  [[nodiscard]] py::tuple observation_shape() const {
    const auto& a = model_.architecture;
    return py::make_tuple(a.in_channels, a.in_height, a.in_width);
  }

 private:
  // Checks the batch and runs the network on it (the GIL released); returns the batch size.
  int forward(const py::array& obs) {
    const auto& a = model_.architecture;
    if (obs.ndim() != 4 || obs.shape(1) != a.in_channels || obs.shape(2) != a.in_height || obs.shape(3) != a.in_width) {
      throw py::value_error("observations must be shaped (batch, " + std::to_string(a.in_channels) + ", " +
                            std::to_string(a.in_height) + ", " + std::to_string(a.in_width) + ")");
    }
    if (!py::isinstance<py::array_t<std::uint8_t>>(obs)) throw py::value_error("observations must be uint8");
    const int batch = static_cast<int>(obs.shape(0));
    if (batch < 1) throw py::value_error("empty batch");
    const auto c = py::array_t<std::uint8_t, py::array::c_style>::ensure(obs);
    if (!ws_ || ws_->max_batch() < batch) {
      ws_ = std::make_unique<nn::Workspace>(net_.layout(), batch, nn::WorkspaceMode::kInference);
    }
    const std::span<const std::uint8_t> bytes(c.data(), static_cast<std::size_t>(c.size()));
    py::gil_scoped_release release;
    net_.forward(*ws_, bytes, batch);
    return batch;
  }

  runtime::RunModel model_;
  nn::Network net_;
  std::unique_ptr<nn::Workspace> ws_;
  Rng rng_;
  std::mutex busy_;  // one act()/value() at a time: they share the workspace and the Rng
};

}  // namespace

void add_policy(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", "A trained policy (Policy.load(run_or_model_dir))")
      .def(py::init<const std::string&, std::uint64_t, int>(), py::arg("path"), py::arg("seed") = 0,
           py::arg("threads") = 1)
      .def("act", &PyPolicy::act, py::arg("observations"), py::arg("greedy") = false,
           "Actions for a (batch, k, H, W) uint8 batch: sampled (the policy's Rng) or the most probable")
      .def("value", &PyPolicy::value, py::arg("observations"), "V(s) for a batch")
      .def_property_readonly("env_id", &PyPolicy::env_id)
      .def_property_readonly("num_actions", &PyPolicy::num_actions)
      .def_property_readonly("observation_shape", &PyPolicy::observation_shape);
}

}  // namespace xacktr::python
