#include <pybind11/stl.h>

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

emu::PreprocessConfig preprocess_from_kwargs(const py::kwargs& kwargs) {
  emu::PreprocessConfig c;
  for (const auto& [key_handle, value] : kwargs) {
    const auto key = key_handle.cast<std::string>();
    if (key == "frame_skip")
      c.frame_skip = value.cast<int>();
    else if (key == "width")
      c.width = value.cast<int>();
    else if (key == "height")
      c.height = value.cast<int>();
    else if (key == "frame_stack")
      c.frame_stack = value.cast<int>();
    else if (key == "grayscale")
      c.grayscale = value.cast<bool>();
    else if (key == "max_pool")
      c.max_pool = value.cast<bool>();
    else if (key == "mask_hud")
      c.mask_hud = value.cast<bool>();
    else if (key == "sticky_action_prob")
      c.sticky_action_prob = value.cast<double>();
    else if (key == "noop_max")
      c.noop_max = value.cast<int>();
    else if (key == "episodic_life")
      c.episodic_life = value.cast<bool>();
    else if (key == "max_episode_steps")
      c.max_episode_steps = value.cast<int>();
    else
      throw py::value_error("unknown preprocessing option '" + key + "'");
  }
  return c;
}

py::array observation_array(const emu::FrameSpec& spec, const std::uint8_t* bytes, int batch, py::handle owner) {
  std::vector<py::ssize_t> shape;
  if (batch > 0) shape.push_back(batch);
  if (spec.layout == emu::PixelLayout::kPlanar) {
    shape.insert(shape.end(), {spec.channels, spec.height, spec.width});
  } else {
    shape.insert(shape.end(), {spec.height, spec.width, spec.channels});
  }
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
  add_policy(m);
  add_dataset(m);
}

}  // namespace xacktr::python
