# dem-bench: the column-collapse benchmark of ../shared/bench/liggghts/CASE.md, run the same way.
add_executable(dem-bench dem_bench.cc column_case.cc flume_case.cc)
target_link_libraries(dem-bench PRIVATE dem_engine dem_scenario)

# Google Benchmark micro-benchmarks of the engine's kernels.
add_executable(engine_microbench engine_microbench.cc column_case.cc flume_case.cc)
target_link_libraries(engine_microbench PRIVATE dem_engine dem_scenario benchmark::benchmark)
