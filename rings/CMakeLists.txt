# xacktr::rings — the lock-free rings (SPSC, MPMC) and their spin-then-park waiting
# (docs/runtime-rings.md). Header-only but for the parking slow paths in src/rings.cpp. Depends on
# core only, so that runtime and metrics (which runtime links) can both use it.
xacktr_add_module(NAME rings DEPS xacktr::core Threads::Threads)
