# Runtime: the actor pipeline (actor threads, inference and learner threads, the
# trainer), its logs and plots, and the communicators of data-parallel runs.
find_package(nlohmann_json 3 REQUIRED)
xacktr_add_module(NAME runtime DEPS xacktr::core xacktr::rings xacktr::emu xacktr::nn xacktr::kfac xacktr::expert
                  Threads::Threads opencv_core opencv_imgproc opencv_imgcodecs PRIVATE_DEPS nlohmann_json::nlohmann_json)

# Open MPI (Debian's libopenmpi-dev) for `mpirun -np N xacktr train`; optional. Sanitizer builds
# leave it out: the MPI library is not instrumented (TSan reports its internals), and the thread
# group communicator runs the same data-parallel code under TSan.
option(XACKTR_MPI "Build the MPI communicator when CMake finds MPI" ON)
if(XACKTR_MPI AND XACKTR_SANITIZER STREQUAL "")
  find_package(MPI COMPONENTS C)
endif()
if(MPI_C_FOUND)
  target_sources(xacktr_runtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/mpi/mpi_communicator.cpp)
  target_link_libraries(xacktr_runtime PRIVATE MPI::MPI_C)
  # The C API only: mpi.h in a C++ file would otherwise pull in the deprecated C++ bindings.
  set_source_files_properties(src/mpi/mpi_communicator.cpp PROPERTIES COMPILE_DEFINITIONS
                              "OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
  set(XACKTR_HAVE_MPI ON CACHE INTERNAL "the runtime has the MPI communicator")
  message(STATUS "xacktr: MPI communicator on (${MPI_C_LIBRARIES})")
else()
  target_sources(xacktr_runtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/mpi/no_mpi.cpp)
  set(XACKTR_HAVE_MPI OFF CACHE INTERNAL "the runtime has the MPI communicator")
  message(STATUS "xacktr: built without MPI (no MPI found, XACKTR_MPI=OFF or a sanitizer build)")
endif()
