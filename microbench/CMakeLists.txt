# Google Benchmark program for the readers and the feature pipeline
# (see docs/benchmarks.md): build/release/microbench/puppetsearch_microbench.
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(puppetsearch_microbench ${bench_sources})
target_include_directories(puppetsearch_microbench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(puppetsearch_microbench PRIVATE ps_app ps_device ps_io ps_features ps_segment ps_retrieval benchmark::benchmark_main
                      puppetsearch_warnings)
target_compile_definitions(puppetsearch_microbench PRIVATE
  PUPPETSEARCH_DATA_DIR="${PUPPETSEARCH_DATA_DIR}")
