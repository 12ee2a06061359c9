# Google Benchmark program for the readers and the feature pipeline
# (see docs/benchmarks.md): build/release/bench/puppetsearch_bench.
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(puppetsearch_bench ${bench_sources})
target_include_directories(puppetsearch_bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(puppetsearch_bench PRIVATE ps_app ps_device ps_io ps_features ps_segment ps_retrieval benchmark::benchmark_main
                      puppetsearch_warnings)
target_compile_definitions(puppetsearch_bench PRIVATE
  PUPPETSEARCH_DATA_DIR="${PUPPETSEARCH_DATA_DIR}")
