// x86-64 micro-architecture levels (x86-64-v2, -v3: AVX2 + FMA, -v4: AVX-512): the highest one the
// CPU runs, and the one a shared library was loaded for. Portable builds ship nn and kfac also as
// glibc-hwcaps/<level>/ variants, of which the dynamic loader loads the highest the CPU supports
// (docs/CONTRIBUTING.md, "ISA variants"); these functions say what happened. Pure, any thread.
#pragma once

#include <string>

namespace xacktr {

// "x86-64-v4", "x86-64-v3", "x86-64-v2" or "baseline": the highest level the CPU supports as glibc
// sees it, GLIBC_TUNABLES masks included (glibc.cpu.hwcaps=-AVX512F makes it x86-64-v3), so the
// level whose glibc-hwcaps folder the loader searches first. "baseline" without glibc 2.33+ or
// on other architectures.
[[nodiscard]] std::string cpu_isa_level();

// Whether the CPU, as glibc sees it (masks included), has AVX2 and FMA.
[[nodiscard]] bool cpu_has_avx2_fma();

// The level the object holding `address` (a function or variable of a library) was loaded for:
// "x86-64-vN" when loaded from a glibc-hwcaps/x86-64-vN/ directory, "baseline" when it is another
// shared library (a file lib*.so*), and "" when the address is in the main program or in a module
// with the libraries linked in statically (a build without ISA variants: one ISA, the one it was
// compiled for), or in no loaded object.
[[nodiscard]] std::string loaded_isa_level(const void* address);

}  // namespace xacktr
