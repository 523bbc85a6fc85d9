# train_bench: end-to-end training throughput (runtime/trainer.h) with the machine limits of each
# stage (env stack, inference, learner), docs/BENCHMARKS.md.
xacktr_add_bench(train_bench train_bench.cpp DEPS xacktr::runtime)
