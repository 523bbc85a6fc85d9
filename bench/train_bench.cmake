# train_bench: end-to-end training throughput (runtime/trainer.h) with the machine limits of each
# stage (env stack, inference, learner), docs/BENCHMARKS.md.
xacktr_add_bench(train_bench train_bench.cpp DEPS xacktr::runtime)
# Part A, the machine limits of each stage.
target_sources(train_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/train_bench_limits.cpp)
