#pragma once
// Which nn / kfac kernels this process runs. A portable build loads one ISA variant of each
// library at start (docs/CONTRIBUTING.md, "ISA variants"); a native or sanitizer build has one.
// Threading: any thread; the answers never change during a process.

#include <string>

namespace xacktr::runtime {

// "nn x86-64-v4 (AVX512, FMA, ...), kfac x86-64-v4" (kfac's instruction sets added only where they
// differ from nn's), or "nn AVX2, FMA, ... (one ISA: a build without ISA variants)". Processes
// whose strings differ round differently: data-parallel ranks compare it (Learner).
[[nodiscard]] std::string loaded_kernels();

// "kernels: " + loaded_kernels() + ", on a x86-64-v4 CPU" (the CPU's own level; not in builds
// without variants): the line `xacktr --version`, `xacktr train` and the benches print.
[[nodiscard]] std::string kernels_description();

}  // namespace xacktr::runtime
