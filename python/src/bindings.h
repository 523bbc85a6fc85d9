// The `xacktr._xacktr` extension module (pybind11): one function per part adds its classes.
// Threading: every binding holds the GIL except where it says it releases it (VectorEnv.step,
// Policy.act / value), during which it touches no Python object.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "xacktr/emu/preprocess.h"

namespace xacktr::python {

namespace py = pybind11;

void add_env(py::module_& m);
void add_vector_env(py::module_& m);
void add_policy(py::module_& m);
void add_dataset(py::module_& m);

// PreprocessConfig from make()'s keyword arguments (frame_skip, width, height, frame_stack,
// grayscale, max_pool, mask_hud, sticky_action_prob, noop_max, episodic_life,
// max_episode_steps); ValueError naming an unknown key.
[[nodiscard]] emu::PreprocessConfig preprocess_from_kwargs(const py::kwargs& kwargs);

// A numpy array of `bytes` shaped like the env's observation ((k, H, W) planar, (H, W, C)
// interleaved), with `batch` > 0 a leading batch axis. With an `owner` it is a read-only view that
// keeps the owner alive; without one (a null handle) a copy.
[[nodiscard]] py::array observation_array(const emu::FrameSpec& spec, const std::uint8_t* bytes, int batch,
                                          py::handle owner);

}  // namespace xacktr::python
