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

# xacktr_add_module(NAME <name> [ISA_VARIANTS | SHARED_FOR_VARIANTS] [DEPS <targets>...]
#                   [PRIVATE_DEPS <targets>...])
# Builds library xacktr_<name> from <dir>/src/*.cpp with public headers in <dir>/include, and the
# alias xacktr::<name>. Sources are globbed so that adding a file needs no CMake edit. Static,
# except in a build with XACKTR_ISA_VARIANTS (docs/CONTRIBUTING.md, "ISA variants"): there a
# module marked ISA_VARIANTS is a shared library that xacktr_add_isa_variants(xacktr_<name>) then builds
# for each x86-64 level, and one marked SHARED_FOR_VARIANTS (a module those link) is shared too,
# so that the process holds one copy of it.
function(xacktr_add_module)
  cmake_parse_arguments(ARG "ISA_VARIANTS;SHARED_FOR_VARIANTS" "NAME" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
  set(kind STATIC)
  if(XACKTR_ISA_VARIANTS AND (ARG_ISA_VARIANTS OR ARG_SHARED_FOR_VARIANTS))
    set(kind SHARED)
  endif()
  add_library(xacktr_${ARG_NAME} ${kind} ${module_sources})
  add_library(xacktr::${ARG_NAME} ALIAS xacktr_${ARG_NAME})
  target_include_directories(xacktr_${ARG_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(xacktr_${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_features(xacktr_${ARG_NAME} PUBLIC cxx_std_20)
  if(kind STREQUAL "SHARED")
    xacktr_bind_locally(xacktr_${ARG_NAME})
  endif()
endfunction()

# A shared library's calls to functions it defines itself stay inside it: the executable's own
# instantiations of the same Eigen templates (built for the baseline ISA) must not interpose on a
# variant's AVX-512 ones. Data (type_info, vtables, statics) stays process-wide.
function(xacktr_bind_locally target)
  target_compile_options(${target} PRIVATE -fno-semantic-interposition)
  target_link_options(${target} PRIVATE -Wl,-Bsymbolic-functions)
endfunction()

# xacktr_add_isa_variants(<target>)
# In a build with XACKTR_ISA_VARIANTS: builds the shared library <target> again for each level of
# XACKTR_ISA_LEVELS, from the same sources with the same options, definitions and links plus
# -march=<level>, as glibc-hwcaps/<level>/lib<target>.so beside lib<target>.so. The dynamic loader loads
# the highest level the CPU supports from there instead of the baseline library next to it
# (glibc's hwcaps subdirectories): one build, kernels chosen per process at start. Call it after
# the target's last target_link_libraries / target_compile_definitions.
function(xacktr_add_isa_variants base)
  if(NOT XACKTR_ISA_VARIANTS)
    return()
  endif()
  get_target_property(sources ${base} SOURCES)
  get_target_property(links ${base} LINK_LIBRARIES)
  get_target_property(includes ${base} INCLUDE_DIRECTORIES)
  get_target_property(definitions ${base} COMPILE_DEFINITIONS)
  get_target_property(options ${base} COMPILE_OPTIONS)
  get_target_property(link_options ${base} LINK_OPTIONS)
  foreach(level IN LISTS XACKTR_ISA_LEVELS)
    string(REPLACE "-" "_" suffix ${level})
    set(variant ${base}_${suffix})
    add_library(${variant} SHARED ${sources})
    if(includes)
      target_include_directories(${variant} PRIVATE ${includes})
    endif()
    if(links)
      target_link_libraries(${variant} PRIVATE ${links})
    endif()
    if(definitions)
      target_compile_definitions(${variant} PRIVATE ${definitions})
    endif()
    if(options)
      target_compile_options(${variant} PRIVATE ${options})
    endif()
    if(link_options)
      target_link_options(${variant} PRIVATE ${link_options})
    endif()
    target_compile_options(${variant} PRIVATE -march=${level})
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${variant} PRIVATE -Wno-maybe-uninitialized)  # see XACKTR_NATIVE above
    endif()
    set_target_properties(${variant} PROPERTIES OUTPUT_NAME ${base} LIBRARY_OUTPUT_DIRECTORY
                                                 $<TARGET_FILE_DIR:${base}>/glibc-hwcaps/${level})
    # Whatever links the baseline library gets the variants built too.
    add_dependencies(${base} ${variant})
  endforeach()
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
