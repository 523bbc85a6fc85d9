xacktr_add_bench(kfac_bench kfac_bench.cpp DEPS xacktr::runtime)
