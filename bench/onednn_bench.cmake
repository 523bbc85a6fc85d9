# oneDNN (Debian libdnnl-dev) is a bench-only, optional dependency: onednn_bench is built when it
# is installed, to compare the network's forward and backward with oneDNN's primitives; nothing
# else links it.
find_package(dnnl CONFIG QUIET)
if(dnnl_FOUND)
  xacktr_add_bench(onednn_bench onednn_bench.cpp DEPS xacktr::nn DNNL::dnnl)
  target_sources(onednn_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/onednn_training.cpp)  # the training chain
  if(XACKTR_OPENMP AND XACKTR_SANITIZER STREQUAL "")
    find_package(OpenMP REQUIRED COMPONENTS CXX)
    target_link_libraries(onednn_bench PRIVATE OpenMP::OpenMP_CXX)
  else()
    set_target_properties(onednn_bench PROPERTIES EXCLUDE_FROM_ALL ON)  # it sets oneDNN's OpenMP team
  endif()
endif()
