xacktr_add_bench(communicator_bench communicator_bench.cpp DEPS xacktr::runtime)
