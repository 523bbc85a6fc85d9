// xacktr._xacktr.AsyncVectorEnv: the asynchronous mode of the vector env (batch_size <
// num_envs) on the runtime's AsyncEnvPool: send() queues actions for some envs and returns at
// once (the GIL is not held while the workers step); recv() returns whichever batch_size envs
// finished first, with their ids. Its arrays are copies (a batch is small), valid for ever.
#include <pybind11/stl.h>

#include "bindings.h"
#include "xacktr/emu/registry.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/async_env_pool.h"

namespace xacktr::python {
namespace {

class PyAsyncVectorEnv {
 public:
  PyAsyncVectorEnv(std::string id, int num_envs, int num_threads, int batch_size, std::uint64_t seed,
                   const py::kwargs& preprocess)
      : id_(std::move(id)),
        num_envs_(num_envs),
        threads_(num_threads),
        batch_size_(batch_size),
        preprocess_(preprocess_from_kwargs(preprocess)),
        seeds_(seed) {
    if (num_envs < 1 || num_envs > 4096) throw py::value_error("num_envs must be 1..4096");
    build(seed);
  }

  // New episodes everywhere, seeded as VectorEnv.reset; returns the first batch_size envs.
  py::tuple reset(const std::optional<std::uint64_t>& seed) {
    {
      const InUse guard(busy_, "this VectorEnv");
      build(seeds_.next(seed));
      pool_->reset();
    }
    py::tuple r = recv();
    return py::make_tuple(r[0], r[4]);
  }

  void send(const py::array& actions, const py::array& env_ids) {
    const InUse guard(busy_, "this VectorEnv");
    const auto a = int_array(actions, "actions", 0, num_actions() - 1);
    const auto ids = int_array(env_ids, "env_ids", 0, num_envs_ - 1);
    if (a.size() != ids.size()) throw py::value_error("actions and env_ids must have the same length");
    pool_->send(a, ids);
  }

  py::tuple recv() {
    const InUse guard(busy_, "this VectorEnv");
    const runtime::ReadyBatch* b = nullptr;
    {
      py::gil_scoped_release release;
      b = &pool_->recv();
    }
    const auto n = static_cast<py::ssize_t>(b->env_ids.size());
    const auto& f = pool_->spec().frame;
    py::array_t<std::uint8_t> obs({n, static_cast<py::ssize_t>(f.channels), static_cast<py::ssize_t>(f.height),
                                   static_cast<py::ssize_t>(f.width)});
    std::copy(b->observations.begin(), b->observations.end(), obs.mutable_data());
    py::array_t<float> rewards(n, b->rewards.data());
    py::array_t<bool> terminated(n);
    py::array_t<bool> truncated(n);
    for (py::ssize_t k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(k);
      terminated.mutable_data()[k] = b->dones[u] != 0 && b->truncated[u] == 0;
      truncated.mutable_data()[k] = b->truncated[u] != 0;
    }
    const py::dict info = batch_info(b->env_ids, b->episodes);
    return py::make_tuple(obs, rewards, terminated, truncated, info);
  }

  [[nodiscard]] int num_actions() const { return static_cast<int>(pool_->spec().action_names.size()); }
  [[nodiscard]] py::tuple observation_shape() const { return frame_shape(pool_->spec().frame); }
  [[nodiscard]] std::vector<std::string> action_meanings() const { return pool_->spec().action_names; }
  [[nodiscard]] std::vector<std::string> milestone_names() const {
    return emu::milestone_names(pool_->spec().milestones);
  }

 private:
  void build(std::uint64_t seed) {
    auto envs = make_envs(id_, num_envs_, preprocess_);
    if (envs.front()->spec().frame.layout != emu::PixelLayout::kPlanar) {
      throw py::value_error("the asynchronous vector env needs planar (grayscale stacked) observations");
    }
    pool_.reset();
    pool_ = std::make_unique<runtime::AsyncEnvPool>(
        std::move(envs), runtime::AsyncEnvPoolOptions{.threads = threads_, .seed = seed, .batch_size = batch_size_});
  }
  std::string id_;
  int num_envs_;
  int threads_;
  int batch_size_;
  emu::PreprocessConfig preprocess_;
  ResetSeeds seeds_;
  std::mutex busy_;
  std::unique_ptr<runtime::AsyncEnvPool> pool_;
};

}  // namespace

void add_async_vector_env(py::module_& m) {
  py::class_<PyAsyncVectorEnv>(m, "AsyncVectorEnv", "The asynchronous vector env (docs/python.md)")
      .def(py::init<std::string, int, int, int, std::uint64_t, const py::kwargs&>(), py::arg("env_id"),
           py::arg("num_envs"), py::arg("num_threads"), py::arg("batch_size"), py::arg("seed") = 0)
      .def("reset", &PyAsyncVectorEnv::reset, py::arg("seed") = py::none())
      .def("send", &PyAsyncVectorEnv::send, py::arg("actions"), py::arg("env_ids"))
      .def("recv", &PyAsyncVectorEnv::recv)
      .def("action_meanings", &PyAsyncVectorEnv::action_meanings)
      .def_property_readonly("num_actions", &PyAsyncVectorEnv::num_actions)
      .def_property_readonly("observation_shape", &PyAsyncVectorEnv::observation_shape)
      .def_property_readonly("milestone_names", &PyAsyncVectorEnv::milestone_names);
}

}  // namespace xacktr::python
