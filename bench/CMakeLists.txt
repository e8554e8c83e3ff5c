add_library(drc_bench_problems STATIC benchmark_problems.cc)
target_link_libraries(drc_bench_problems PUBLIC drc_solvers nlohmann_json::nlohmann_json)
target_compile_definitions(drc_bench_problems PRIVATE DRC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

add_executable(solve_benchmark solve_benchmark.cc)
target_link_libraries(solve_benchmark PRIVATE drc_bench_problems benchmark::benchmark)

add_executable(benchmark_problems_test benchmark_problems_test.cc)
target_link_libraries(benchmark_problems_test PRIVATE drc_bench_problems GTest::gmock_main)
gtest_discover_tests(benchmark_problems_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(step_benchmark step_benchmark.cc)
target_link_libraries(step_benchmark PRIVATE drc_solvers benchmark::benchmark)

add_executable(closed_loop_benchmark closed_loop_benchmark.cc)
target_link_libraries(closed_loop_benchmark PRIVATE drc_solvers benchmark::benchmark)
