xacktr_add_bench(async_env_bench async_env_bench.cpp DEPS xacktr::runtime)
