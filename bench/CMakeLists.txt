add_library(drc_bench_problems STATIC benchmark_problems.cc)
target_link_libraries(drc_bench_problems PUBLIC drc_solvers_program nlohmann_json::nlohmann_json)
target_compile_definitions(drc_bench_problems PRIVATE DRC_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/bench/data")

add_executable(solve_benchmark solve_benchmark.cc)
target_link_libraries(solve_benchmark PRIVATE drc_bench_problems benchmark::benchmark)

add_executable(benchmark_problems_test benchmark_problems_test.cc)
target_link_libraries(benchmark_problems_test PRIVATE drc_bench_problems GTest::gmock_main)
gtest_discover_tests(benchmark_problems_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The timed closed loop of the step benchmarks.
add_library(drc_bench_steps STATIC closed_loop_steps.cc)
target_link_libraries(drc_bench_steps PUBLIC drc_solvers_mpc benchmark::benchmark)

add_executable(step_benchmark step_benchmark.cc)
target_link_libraries(step_benchmark PRIVATE drc_bench_steps)

add_executable(closed_loop_benchmark closed_loop_benchmark.cc)
target_link_libraries(closed_loop_benchmark PRIVATE drc_solvers_mpc benchmark::benchmark)

# A drcd child process for benchmarks that talk to the real daemon.
add_library(drc_bench_process STATIC drcd_process.cc)
target_link_libraries(drc_bench_process PUBLIC drc_common PRIVATE PkgConfig::HTTPLIB)

# drcd over HTTP and DDS (steps, throughput) against the in-process solve.
add_executable(http_benchmark http_benchmark.cc http_bench_fixture.cc http_step_benchmarks.cc
                              http_throughput_benchmark.cc)
target_link_libraries(http_benchmark PRIVATE drc_bench_process drc_operations drc_dds_client benchmark::benchmark PkgConfig::HTTPLIB
                                             nlohmann_json::nlohmann_json)
target_compile_definitions(http_benchmark PRIVATE DRC_DRCD_PATH="$<TARGET_FILE:drcd>"
                                                  DRC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(http_benchmark drcd)

add_executable(scaling_benchmark scaling_benchmark.cc)
target_link_libraries(scaling_benchmark PRIVATE drc_bench_steps)
