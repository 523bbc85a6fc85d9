# Shared build helpers. Module CMakeLists.txt files use these instead of repeating target set-up.

function(xacktr_configure_toolchain_flags)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-restrict)  # GCC 12 false positive on std::string concatenation (PR105651)
  endif()
  if(XACKTR_NATIVE)
    add_compile_options(-march=native)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # GCC 12 false positive inside its own avx512fintrin.h (`__Y = __Y` of the _mm512_undefined_*
      # helpers), reached through Eigen's AVX-512 reductions: thousands of lines per build.
      add_compile_options(-Wno-maybe-uninitialized)
    endif()
  endif()
  if(XACKTR_SANITIZER STREQUAL "address")
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
  elseif(XACKTR_SANITIZER STREQUAL "thread")
    add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
    add_link_options(-fsanitize=thread)
  elseif(XACKTR_SANITIZER STREQUAL "fuzzer")
    # libFuzzer builds (clang): coverage for the fuzzer in every target, ASan + UBSan; only the
    # fuzz/ harnesses link libFuzzer's main (-fsanitize=fuzzer).
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
  elseif(NOT XACKTR_SANITIZER STREQUAL "")
    message(FATAL_ERROR "XACKTR_SANITIZER must be '', 'address', 'thread' or 'fuzzer', not '${XACKTR_SANITIZER}'")
  endif()
  if(NOT XACKTR_SANITIZER STREQUAL "")
    # The rings check their single-producer / single-consumer roles (runtime/blocking_ring.h).
    add_compile_definitions(XACKTR_RING_ROLE_CHECKS=1)
  endif()
endfunction()

# xacktr_add_module(NAME <name> [DEPS <targets>...] [PRIVATE_DEPS <targets>...])
# Builds library xacktr_<name> from <dir>/src/*.cpp with public headers in <dir>/include, and the
# alias xacktr::<name>. Sources are globbed so that adding a file needs no CMake edit.
function(xacktr_add_module)
  cmake_parse_arguments(ARG "" "NAME" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
  add_library(xacktr_${ARG_NAME} STATIC ${module_sources})
  add_library(xacktr::${ARG_NAME} ALIAS xacktr_${ARG_NAME})
  target_include_directories(xacktr_${ARG_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(xacktr_${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_features(xacktr_${ARG_NAME} PUBLIC cxx_std_20)
endfunction()

# xacktr_add_test_dir(<module> DEPS <targets>...)
# One GoogleTest executable per tests/<module>/ folder (all *_test.cpp in it), registered with
# ctest through gtest_discover_tests. Tests that read shared test data get XACKTR_SOURCE_DIR.
function(xacktr_add_test_dir module)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT test_sources)
    return()
  endif()
  set(exe xacktr_${module}_tests)
  add_executable(${exe} ${test_sources})
  target_link_libraries(${exe} PRIVATE ${ARG_DEPS} xacktr_test_support GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
