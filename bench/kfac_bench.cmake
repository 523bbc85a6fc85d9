xacktr_add_bench(kfac_bench kfac_bench.cpp DEPS xacktr::runtime)
# --accuracy: the low-rank A side against the exact factored damping.
target_sources(kfac_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/kfac_bench_accuracy.cpp)
# --layers: the optimizer alone, per layer.
target_sources(kfac_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/kfac_bench_layers.cpp)
