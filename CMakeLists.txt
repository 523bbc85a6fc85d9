cmake_minimum_required(VERSION 3.25)
project(xacktr VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Expert-augmented ACKTR training on multicore CPUs")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Every project option carries the XACKTR_ prefix.
option(XACKTR_BUILD_TESTS "Build the GoogleTest suites" ON)
option(XACKTR_BUILD_BENCH "Build the bench/ programs" ON)
option(XACKTR_BUILD_APPS "Build the xacktr command-line tool" ON)
option(XACKTR_NATIVE "Tune for the build machine (-march=native); off for portable binaries" OFF)
option(XACKTR_BUILD_FUZZ "Build the fuzz/ libFuzzer harnesses (needs clang and XACKTR_SANITIZER=fuzzer)" OFF)
# The Python module needs position-independent static libraries; sanitizer builds skip it (a
# sanitizer runtime would have to be preloaded into the interpreter).
option(XACKTR_BUILD_PYTHON "Build the Python package (python/, needs pybind11-dev) when not a sanitizer build" ON)
set(XACKTR_SANITIZER "" CACHE STRING
    "Sanitizer build: '', 'address' (ASan+UBSan), 'thread' (TSan) or 'fuzzer' (libFuzzer coverage + ASan+UBSan, clang)")
# Portable x86-64 builds carry nn and kfac (the network and the optimizer: nearly all of the
# arithmetic) also built for x86-64-v3 (AVX2, FMA) and x86-64-v4 (AVX-512), as shared libraries
# in glibc-hwcaps/ subdirectories; the dynamic loader picks the best the CPU runs (docs/CONTRIBUTING.md,
# "ISA variants"). Off for native builds (already tuned) and sanitizer builds (static, one ISA).
# glibc 2.33 or later: the first whose loader searches glibc-hwcaps/ folders.
include(CheckCSourceCompiles)
check_c_source_compiles("#include <gnu/libc-version.h>
#if !defined(__GLIBC__) || __GLIBC__ < 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ < 33)
#error glibc too old
#endif
int main(void) { return gnu_get_libc_version() == 0; }" XACKTR_HAVE_GLIBC_HWCAPS)
set(xacktr_isa_variants_default OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND XACKTR_HAVE_GLIBC_HWCAPS)
  set(xacktr_isa_variants_default ON)
endif()
option(XACKTR_ISA_VARIANTS "Portable builds: nn and kfac also for x86-64-v3 and -v4, chosen by the loader at start"
       ${xacktr_isa_variants_default})
set(XACKTR_ISA_LEVELS x86-64-v3 x86-64-v4)
# Native and sanitizer builds have one ISA whatever the option says (it may be cached ON from
# before such a setting).
if(XACKTR_ISA_VARIANTS AND (XACKTR_NATIVE OR NOT XACKTR_SANITIZER STREQUAL ""))
  message(STATUS "xacktr: no ISA variants in a native or sanitizer build")
  set(XACKTR_ISA_VARIANTS OFF)
endif()
# Build-tree RUNPATHs relative to $ORIGIN, so that a build folder still runs after it is moved.
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

include(cmake/XacktrHelpers.cmake)
xacktr_configure_toolchain_flags()
if(XACKTR_BUILD_PYTHON AND XACKTR_SANITIZER STREQUAL "")
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Eigen never parallelises a product by itself: nn and kfac split their work over their own
# threads (docs/CONTRIBUTING.md, "Threads"), and Eigen's parallel GEMM spin-waits once per depth
# block, which collapses when the other core is busy. Defined for every target, so every
# translation unit instantiates Eigen's products alike whether or not it is built with OpenMP
# (otherwise the linker keeps one instantiation, and a thread of kfac, built without OpenMP, ran
# OpenMP-parallel GEMMs on its own team).
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
# One Eigen memory ABI for every translation unit, whatever its -march: matrices allocated by an
# AVX-512 variant of nn (64-byte aligned, by Eigen's own aligned malloc) are freed by baseline code
# (which would otherwise align to 16 bytes and call free() directly), and fixed-size members lay out
# alike. 64 is AVX-512's alignment; narrower ISAs only over-align.
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=64)
# Optional, for the K-FAC refreshes' eigendecompositions (docs/kfac.md, "Eigendecompositions"):
# the generic liblapack.so.3, the one the Debian alternatives select (as OpenCV's, so one LAPACK and
# one OpenBLAS per process whichever alternative is active). kfac picks at run time: LAPACK's ssyevd
# when an OpenBLAS answers, Eigen's solver otherwise (netlib's reference LAPACK is slower).
option(XACKTR_USE_LAPACK "K-FAC eigendecompositions through the system LAPACK when it is an OpenBLAS" ON)
if(XACKTR_USE_LAPACK)
  set(BLA_VENDOR Generic)
  find_package(LAPACK QUIET)
endif()
if(LAPACK_FOUND)
  message(STATUS "xacktr: K-FAC eigendecompositions: ssyevd from ${LAPACK_LIBRARIES} when an OpenBLAS answers it, else Eigen")
else()
  message(STATUS "xacktr: K-FAC eigendecompositions: Eigen (no LAPACK found)")
endif()
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs highgui videoio)

if(XACKTR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(XACKTR_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Modules, lowest first: each depends only on those above it.
add_subdirectory(core)
add_subdirectory(emu)
foreach(module_dir roms-free-levels nn kfac expert rings metrics runtime)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module_dir}/CMakeLists.txt)
    add_subdirectory(${module_dir})
  endif()
endforeach()

if(XACKTR_BUILD_PYTHON AND XACKTR_SANITIZER STREQUAL "")
  add_subdirectory(python)
endif()
if(XACKTR_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  add_subdirectory(apps)
endif()
if(XACKTR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(XACKTR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(XACKTR_BUILD_FUZZ)
  if(NOT XACKTR_SANITIZER STREQUAL "fuzzer" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "XACKTR_BUILD_FUZZ needs clang and XACKTR_SANITIZER=fuzzer (the `fuzz` preset)")
  endif()
  add_subdirectory(fuzz)
endif()
