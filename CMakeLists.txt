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
set(XACKTR_SANITIZER "" CACHE STRING "Sanitizer build: '', 'address' (ASan+UBSan) or 'thread' (TSan)")

include(cmake/XacktrHelpers.cmake)
xacktr_configure_toolchain_flags()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Eigen never parallelises a product by itself: nn and kfac split their work over their own
# threads (docs/CONTRIBUTING.md, "Threads"), and Eigen's parallel GEMM spin-waits once per depth
# block, which collapses when the other core is busy. Defined for every target, so every
# translation unit instantiates Eigen's products alike whether or not it is built with OpenMP
# (otherwise the linker keeps one instantiation, and a thread of kfac, built without OpenMP, ran
# OpenMP-parallel GEMMs on its own team).
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
# Optional, for the K-FAC refreshes' eigendecompositions (docs/kfac.md, "Eigendecompositions"):
# LAPACK's ssyevd from Debian's serial OpenBLAS (libopenblas-serial-dev), found by its CMake
# package in its own directory only. The generic liblapack / libopenblas names follow the Debian
# alternatives, which may select netlib's reference LAPACK (3x slower than Eigen's solver here) or
# a threaded OpenBLAS. Without it the refreshes use Eigen's SelfAdjointEigenSolver.
option(XACKTR_USE_OPENBLAS "K-FAC eigendecompositions through the serial OpenBLAS's LAPACK when it is installed" ON)
if(XACKTR_USE_OPENBLAS)
  find_package(OpenBLAS CONFIG QUIET PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial/cmake/openblas
               NO_DEFAULT_PATH)
endif()
if(OpenBLAS_FOUND)
  message(STATUS "xacktr: K-FAC eigendecompositions: LAPACK ssyevd from ${OpenBLAS_LIBRARIES}")
else()
  message(STATUS "xacktr: K-FAC eigendecompositions: Eigen (libopenblas-serial-dev not found)")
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
foreach(module_dir roms-free-levels nn kfac expert metrics runtime)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module_dir}/CMakeLists.txt)
    add_subdirectory(${module_dir})
  endif()
endforeach()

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
