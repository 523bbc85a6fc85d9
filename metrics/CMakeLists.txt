# xacktr::metrics — metrics export over Eclipse Cyclone DDS (docs/metrics.md).
# Its own module so that nothing else needs DDS to build. Depends on core and rings (the
# exporter's MPMC ring), not on runtime (runtime links metrics).
find_package(CycloneDDS REQUIRED)

# IDL → C types and topic descriptors (generated into this binary dir, compiled as C).
idlc_generate(TARGET xacktr_metrics_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/xacktr_metrics.idl)

xacktr_add_module(NAME metrics DEPS xacktr::core xacktr::rings CycloneDDS::ddsc Threads::Threads
                  PRIVATE_DEPS xacktr_metrics_idl)

# The shipped loopback configuration, for tests and for the docs' examples.
set(XACKTR_METRICS_LOOPBACK_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/config/cyclonedds-loopback.xml
    CACHE INTERNAL "Cyclone DDS loopback-only configuration shipped with xacktr::metrics")

# The metrics tests need a second process: tests/metrics/peer.cmake builds it and hands its path
# to the test executable. tests/CMakeLists.txt creates that target after all modules, so the file
# is included deferred, at the end of the top-level directory.
if(XACKTR_BUILD_TESTS AND EXISTS ${PROJECT_SOURCE_DIR}/tests/metrics/peer.cmake)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL include ${PROJECT_SOURCE_DIR}/tests/metrics/peer.cmake)
endif()
