xacktr_add_bench(actor_pool_bench actor_pool_bench.cpp DEPS xacktr::runtime)
