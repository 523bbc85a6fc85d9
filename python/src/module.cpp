#include <pybind11/stl.h>

#include <algorithm>
#include <functional>
#include <vector>

#include "bindings.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/registry.h"

namespace xacktr::python {
namespace {

// xacktr errors keep their message: a caller's mistake is a ValueError, a damaged file an
// xacktr.BadInputError (a ValueError too), an unreadable one an OSError.
void translate_errors(py::module_& m) {
  static py::exception<Error> bad_input(m, "BadInputError", PyExc_ValueError);
  static py::exception<Error> internal(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator(
      [](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param): pybind11 signature
        try {
          if (p) std::rethrow_exception(p);
        } catch (const Error& e) {
          switch (e.kind()) {
            case ErrorKind::kInvalidArgument:
              PyErr_SetString(PyExc_ValueError, e.what());
              return;
            case ErrorKind::kBadInput:
              PyErr_SetString(bad_input.ptr(), e.what());
              return;
            case ErrorKind::kIo:
              PyErr_SetString(PyExc_OSError, e.what());
              return;
            case ErrorKind::kInternal:
              break;
          }
          PyErr_SetString(internal.ptr(), e.what());
        }
      });
}

}  // namespace

namespace {

// The keyword options of make / VectorEnv, one entry each: its PreprocessConfig field as a Python
// object and back (cast errors become the caller's ValueError).
struct PreprocessOption {
  const char* name;
  std::function<py::object(const emu::PreprocessConfig&)> get;
  std::function<void(emu::PreprocessConfig&, const py::handle&)> set;
};

template <typename T, typename Field>
PreprocessOption option(const char* name, Field emu::PreprocessConfig::*field) {
  return {name, [field](const emu::PreprocessConfig& c) { return py::cast(static_cast<T>(c.*field)); },
          [field](emu::PreprocessConfig& c, const py::handle& v) { c.*field = v.cast<T>(); }};
}

const std::vector<PreprocessOption>& preprocess_options() {
  static const std::vector<PreprocessOption> options = {
      option<int>("frame_skip", &emu::PreprocessConfig::frame_skip),
      option<int>("width", &emu::PreprocessConfig::width),
      option<int>("height", &emu::PreprocessConfig::height),
      option<int>("frame_stack", &emu::PreprocessConfig::frame_stack),
      option<bool>("grayscale", &emu::PreprocessConfig::grayscale),
      option<bool>("max_pool", &emu::PreprocessConfig::max_pool),
      option<bool>("mask_hud", &emu::PreprocessConfig::mask_hud),
      option<double>("sticky_action_prob", &emu::PreprocessConfig::sticky_action_prob),
      option<int>("noop_max", &emu::PreprocessConfig::noop_max),
      option<bool>("episodic_life", &emu::PreprocessConfig::episodic_life),
      option<int>("max_episode_steps", &emu::PreprocessConfig::max_episode_steps),
  };
  return options;
}

}  // namespace

emu::PreprocessConfig preprocess_from_kwargs(const py::kwargs& kwargs) {
  emu::PreprocessConfig c;
  const auto& options = preprocess_options();
  for (const auto& [key_handle, value] : kwargs) {
    const auto key = key_handle.cast<std::string>();
    const auto it = std::find_if(options.begin(), options.end(), [&](const auto& o) { return key == o.name; });
    if (it == options.end()) throw py::value_error("unknown preprocessing option '" + key + "'");
    try {
      it->set(c, value);
    } catch (const py::cast_error&) {
      throw py::value_error("preprocessing option '" + key +
                            "' has the wrong type: " + py::str(py::type::of(value)).cast<std::string>());
    }
  }
  return c;
}

py::dict preprocess_to_kwargs(const emu::PreprocessConfig& config) {
  py::dict d;
  for (const auto& o : preprocess_options()) d[o.name] = o.get(config);
  return d;
}

py::tuple frame_shape(const emu::FrameSpec& f) {
  if (f.layout == emu::PixelLayout::kPlanar) return py::make_tuple(f.channels, f.height, f.width);
  return py::make_tuple(f.height, f.width, f.channels);
}

std::vector<std::unique_ptr<emu::Env>> make_envs(const std::string& id, int n,
                                                 const emu::PreprocessConfig& preprocess) {
  std::vector<std::unique_ptr<emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) envs.push_back(emu::make_preprocessed(emu::make_env(id), preprocess));
  return envs;
}

py::dict batch_info(std::span<const int> env_ids, std::span<const runtime::EpisodeRecord> episodes) {
  const auto n = static_cast<py::ssize_t>(env_ids.size());
  py::array_t<double> returns(n);
  py::array_t<std::int32_t> lengths(n);
  py::array_t<std::uint32_t> milestones(n);
  std::fill_n(returns.mutable_data(), n, 0.0);
  std::fill_n(lengths.mutable_data(), n, 0);
  std::fill_n(milestones.mutable_data(), n, 0U);
  for (const auto& e : episodes) {
    const auto row = std::find(env_ids.begin(), env_ids.end(), e.env_index) - env_ids.begin();
    returns.mutable_data()[row] = e.episode_return;
    lengths.mutable_data()[row] = e.length_steps;
    milestones.mutable_data()[row] = e.milestones;
  }
  py::dict info;
  info["env_id"] = py::array_t<std::int32_t>(n, env_ids.data());
  info["episode_return"] = returns;
  info["episode_length"] = lengths;
  info["episode_milestones"] = milestones;
  return info;
}

int action_from(const py::handle& action, int num_actions) {
  const bool integer = py::isinstance<py::int_>(action) && !py::isinstance<py::bool_>(action);
  const bool numpy_integer = py::isinstance(action, py::module_::import("numpy").attr("integer"));
  if (!integer && !numpy_integer) {
    throw py::value_error("action must be an integer, not " + py::str(py::type::of(action)).cast<std::string>());
  }
  const py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(action.ptr()));
  if (!index) throw py::error_already_set();
  int overflow = 0;
  const long long a = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow != 0 || a < 0 || a >= num_actions) {
    throw py::value_error("action " + py::str(action).cast<std::string>() + " out of range 0.." +
                          std::to_string(num_actions - 1));
  }
  return static_cast<int>(a);
}

std::vector<int> int_array(const py::array& a, const char* what, long long lo, long long hi) {
  if (a.ndim() != 1) throw py::value_error(std::string(what) + " must be a 1-d integer array");
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u') {
    throw py::value_error(std::string(what) + " must have an integer dtype, not " +
                          py::str(a.dtype()).cast<std::string>());
  }
  const auto wide = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!wide) throw py::value_error(std::string(what) + ": values do not fit a 64-bit integer");
  std::vector<int> out;
  out.reserve(static_cast<std::size_t>(wide.size()));
  for (py::ssize_t i = 0; i < wide.size(); ++i) {
    const long long v = wide.data()[i];
    if (v < lo || v > hi) {
      throw py::value_error(std::string(what) + "[" + std::to_string(i) + "] = " + std::to_string(v) +
                            " out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    out.push_back(static_cast<int>(v));
  }
  return out;
}

py::array observation_array(const emu::FrameSpec& spec, const std::uint8_t* bytes, int batch, py::handle owner) {
  std::vector<py::ssize_t> shape;
  if (batch > 0) shape.push_back(batch);
  for (const auto d : frame_shape(spec)) shape.push_back(d.cast<py::ssize_t>());
  py::array a(py::dtype::of<std::uint8_t>(), shape, {}, bytes, owner);
  if (owner) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

PYBIND11_MODULE(_xacktr, m) {
  m.doc() = "xacktr environments, vector envs, expert datasets and trained policies (docs/python.md)";
  translate_errors(m);
  m.def(
      "env_ids",
      [] {
        std::vector<std::string> ids;
        for (const auto& f : emu::env_families()) ids.insert(ids.end(), f.examples.begin(), f.examples.end());
        return ids;
      },
      "Example env ids of every registered family (any cart:PATH also works)");
  add_env(m);
  add_vector_env(m);
  add_async_vector_env(m);
  add_policy(m);
  add_dataset(m);
}

}  // namespace xacktr::python
