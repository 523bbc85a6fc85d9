# libFuzzer harnesses (docs/fuzzing.md), one per file; built by the `fuzz` preset (clang,
# XACKTR_SANITIZER=fuzzer: every library compiled with -fsanitize=fuzzer-no-link,address,undefined).
# fuzz_seeds writes their seed corpora from the real content; scripts/fuzz.sh runs them all.
add_library(xacktr_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(xacktr_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${PROJECT_SOURCE_DIR}/tests/kfac)  # kfac_test_util.h: random rows
target_link_libraries(xacktr_fuzz_support PUBLIC xacktr::emu xacktr::kfac xacktr::nn)

# xacktr_add_fuzzer(<name> DEPS <targets>...): fuzz/<name>.cpp linked with libFuzzer's main.
function(xacktr_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE xacktr_fuzz_support ${ARG_DEPS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY XACKTR_FUZZERS ${name})
endfunction()

xacktr_add_fuzzer(fuzz_format_header DEPS xacktr::core)
xacktr_add_fuzzer(fuzz_cartridge DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_maze_level DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_console_snapshot DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_maze_snapshot DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_wrapper_snapshot DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_action_list DEPS xacktr::emu)
xacktr_add_fuzzer(fuzz_expert_dataset DEPS xacktr::expert)
xacktr_add_fuzzer(fuzz_nn_checkpoint DEPS xacktr::nn)
xacktr_add_fuzzer(fuzz_kfac_state DEPS xacktr::kfac)
xacktr_add_fuzzer(fuzz_train_config DEPS xacktr::runtime)
xacktr_add_fuzzer(fuzz_run_state DEPS xacktr::runtime)
xacktr_add_fuzzer(fuzz_optimizer_state DEPS xacktr::runtime)
target_include_directories(fuzz_run_state PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)  # train_checkpoint.h

add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE xacktr_fuzz_support xacktr::expert xacktr::runtime)
target_include_directories(fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_compile_definitions(fuzz_seeds PRIVATE XACKTR_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              XACKTR_FUZZ_CART_DIR="${PROJECT_BINARY_DIR}/roms-free-levels/carts")
