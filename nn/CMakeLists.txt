# nn: the policy/value network (im2col + Eigen GEMM), its initialisation, losses and checkpoints.
xacktr_add_module(NAME nn ISA_VARIANTS DEPS xacktr::core Eigen3::Eigen)

# Eigen's GEMM (and the lowering loops in nn/src) parallelise with OpenMP. ThreadSanitizer cannot
# see libgomp's synchronisation, so any sanitizer build goes without it.
option(XACKTR_OPENMP "Parallelise nn's GEMMs and lowering loops with OpenMP" ON)
if(XACKTR_OPENMP AND XACKTR_SANITIZER STREQUAL "")
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  # PUBLIC: every translation unit that includes Eigen must agree on EIGEN_HAS_OPENMP.
  target_link_libraries(xacktr_nn PUBLIC OpenMP::OpenMP_CXX)
  message(STATUS "xacktr nn: OpenMP on")
else()
  message(STATUS "xacktr nn: OpenMP off")
endif()
xacktr_add_isa_variants(xacktr_nn)
