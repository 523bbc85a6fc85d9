# ring_bench: the lock-free rings (rings/) against moodycamel's queues,
# boost::lockfree::spsc_queue and a mutex queue (docs/runtime-rings.md). The comparators are
# header-only Debian packages used by this benchmark alone; each is skipped when absent.
xacktr_add_bench(ring_bench ring_bench.cpp DEPS xacktr::rings Threads::Threads)
# Split by peer group: the shared harness (ring_bench_harness.h), throughput, frame transfer.
target_sources(ring_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/ring_bench_throughput.cpp
                                  ${CMAKE_CURRENT_LIST_DIR}/ring_bench_frames.cpp)

find_path(XACKTR_READERWRITERQUEUE_INCLUDE_DIR readerwriterqueue/readerwriterqueue.h)
if(XACKTR_READERWRITERQUEUE_INCLUDE_DIR)
  target_include_directories(ring_bench SYSTEM PRIVATE ${XACKTR_READERWRITERQUEUE_INCLUDE_DIR})
  target_compile_definitions(ring_bench PRIVATE XACKTR_HAVE_READERWRITERQUEUE=1)
else()
  message(STATUS "ring_bench: moodycamel ReaderWriterQueue not found (Debian: libreaderwriterqueue-dev), comparator skipped")
endif()

find_path(XACKTR_CONCURRENTQUEUE_INCLUDE_DIR concurrentqueue/concurrentqueue.h)
if(XACKTR_CONCURRENTQUEUE_INCLUDE_DIR)
  target_include_directories(ring_bench SYSTEM PRIVATE ${XACKTR_CONCURRENTQUEUE_INCLUDE_DIR})
  target_compile_definitions(ring_bench PRIVATE XACKTR_HAVE_CONCURRENTQUEUE=1)
else()
  message(STATUS "ring_bench: moodycamel ConcurrentQueue not found (Debian: libconcurrentqueue-dev), comparator skipped")
endif()

find_package(Boost 1.74 QUIET)
if(Boost_FOUND)
  target_link_libraries(ring_bench PRIVATE Boost::headers)
  target_compile_definitions(ring_bench PRIVATE XACKTR_HAVE_BOOST_LOCKFREE=1)
else()
  message(STATUS "ring_bench: Boost headers not found (Debian: libboost-dev), boost::lockfree comparator skipped")
endif()
