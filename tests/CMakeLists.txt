add_library(xacktr_test_support STATIC support/testdata.cpp)
target_include_directories(xacktr_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(xacktr_test_support PUBLIC GTest::gtest xacktr::core)
target_compile_definitions(xacktr_test_support PRIVATE XACKTR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(XACKTR_ISA_VARIANTS)
  list(JOIN XACKTR_ISA_LEVELS " " levels)
  target_compile_definitions(xacktr_test_support PUBLIC XACKTR_ISA_VARIANT_LEVELS="${levels}")
endif()

# One executable per module folder; a module's tests link that module (and what it pulls in).
xacktr_add_test_dir(core DEPS xacktr::core)
xacktr_add_test_dir(emu DEPS xacktr::emu)
foreach(module nn kfac expert rings metrics runtime)
  if(TARGET xacktr::${module})
    xacktr_add_test_dir(${module} DEPS xacktr::${module})
  endif()
endforeach()

# The nn tests export their symbols (-rdynamic), among them the baseline Eigen instantiations they
# run themselves, as a program embedding Python or loading plugins does: nn's calls must still
# bind to its own variant's copies (BuildInfo.NnCallsItsOwnGemmNotTheExecutables).
if(TARGET xacktr_nn_tests)
  set_target_properties(xacktr_nn_tests PROPERTIES ENABLE_EXPORTS ON)
endif()

# Portable builds: the nn and kfac suites again with the loader held to each lower variant
# (GLIBC_TUNABLES hides CPU features from it), so that on a CPU that runs x86-64-v4 every shipped
# variant passes them (on a lower CPU the runs repeat the levels it has).
if(XACKTR_ISA_VARIANTS)
  set(isa_masks "x86-64-v3=-AVX512F" "baseline=-AVX2")
  foreach(module nn kfac)
    foreach(entry IN LISTS isa_masks)
      string(REPLACE "=" ";" pair ${entry})
      list(GET pair 0 cap)
      list(GET pair 1 mask)
      # Its own TMPDIR: ctest runs these beside the same tests registered one by one, and some
      # use fixed folder names under the temporary directory.
      set(tmp ${CMAKE_CURRENT_BINARY_DIR}/isa_variant_tmp/${module}.${cap})
      file(MAKE_DIRECTORY ${tmp})
      add_test(NAME ${module}.isa_variant.${cap} COMMAND xacktr_${module}_tests)
      set_tests_properties(${module}.isa_variant.${cap} PROPERTIES TIMEOUT 600 ENVIRONMENT
                           "GLIBC_TUNABLES=glibc.cpu.hwcaps=${mask};TMPDIR=${tmp}")
    endforeach()
  endforeach()
endif()

# Data-parallel training over Open MPI (tests/mpi): one GoogleTest executable that mpiexec runs
# on 2 ranks (root needs Open MPI's OMPI_ALLOW_RUN_AS_ROOT pair, 2 ranks on 2 cores
# --oversubscribe), and the tool under mpirun, a killed rank included.
if(XACKTR_HAVE_MPI)
  add_executable(xacktr_mpi_tests mpi/mpi_communicator_test.cpp mpi/mpi_trainer_test.cpp)
  target_include_directories(xacktr_mpi_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
  target_link_libraries(xacktr_mpi_tests PRIVATE xacktr::runtime xacktr_test_support GTest::gtest_main)
  set(mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  add_test(NAME mpi.two_ranks COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -np 2 $<TARGET_FILE:xacktr_mpi_tests>)
  set_tests_properties(mpi.two_ranks PROPERTIES TIMEOUT 300 ENVIRONMENT "${mpi_env}")
  if(TARGET xacktr)
    add_test(NAME mpi.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_cli_test.sh ${MPIEXEC_EXECUTABLE}
                                  $<TARGET_FILE:xacktr> ${CMAKE_CURRENT_BINARY_DIR}/mpi_work)
    set_tests_properties(mpi.cli PROPERTIES TIMEOUT 300 ENVIRONMENT "${mpi_env}")
  endif()
endif()

# The command-line tool end to end (release-type builds only: the tsan preset builds no apps).
if(TARGET xacktr)
  add_test(NAME cli.end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:xacktr>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 600)
endif()

# The Python package (tests/python, pytest) when python/ built it. XACKTR_MODELS_DIR: the shipped
# models; XACKTR_TOOL: the command-line tool, to compare the bindings with it.
if(TARGET xacktr_python)
  add_test(NAME python.pytest
           COMMAND ${XACKTR_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set(python_env "PYTHONPATH=${XACKTR_PYTHON_DIR}" "XACKTR_MODELS_DIR=${PROJECT_SOURCE_DIR}/models"
                 "XACKTR_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/python_work")
  if(TARGET xacktr)
    list(APPEND python_env "XACKTR_TOOL=$<TARGET_FILE:xacktr>")
  endif()
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 900 ENVIRONMENT "${python_env}")
endif()
