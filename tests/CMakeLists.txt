# Cross-layer tests (CLI, contracts) live here; unit tests sit beside their code.

# Every example request in examples/ (the README's worked examples) runs
# through the drc command and must answer with its key field.
foreach(example scenario-count tighten-linear tighten-kernel solve mmd radius)
  string(REGEX REPLACE "-(linear|kernel)$" "" operation ${example})
  add_test(NAME readme_example_${example}
           COMMAND drc ${operation} ${PROJECT_SOURCE_DIR}/examples/${example}.json)
endforeach()
set_tests_properties(readme_example_scenario-count PROPERTIES PASS_REGULAR_EXPRESSION "\"exact\": 22")
set_tests_properties(readme_example_tighten-linear PROPERTIES PASS_REGULAR_EXPRESSION "\"b_tightened\": 2.662922")
set_tests_properties(readme_example_tighten-kernel PROPERTIES PASS_REGULAR_EXPRESSION "\"satisfied\": true")
set_tests_properties(readme_example_solve PROPERTIES PASS_REGULAR_EXPRESSION "\"status\": \"optimal\"")
set_tests_properties(readme_example_mmd PROPERTIES PASS_REGULAR_EXPRESSION "\"mmd2_unbiased\": 0.46593")
set_tests_properties(readme_example_radius PROPERTIES PASS_REGULAR_EXPRESSION "\"concentration\": 0.59128")

# drcd end to end on 127.0.0.1 (curl + jq): endpoints, errors, kill -9 and
# restart with a bit-identical next step, an experiment, SIGTERM.
add_test(NAME drcd_end_to_end
         COMMAND ${PROJECT_SOURCE_DIR}/tests/drcd_end_to_end.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_end_to_end PROPERTIES TIMEOUT 600)

# The contract enforced: Spectral lints api/openapi.yaml, then drcd runs
# behind Prism's validating proxy and every endpoint is driven through it.
add_test(NAME drcd_contract
         COMMAND ${PROJECT_SOURCE_DIR}/tests/drcd_contract_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_contract PROPERTIES TIMEOUT 600)

# issue 4's robustness cases on 127.0.0.1: a request deadline (504), a full
# queue (503 + Retry-After), a worker SIGKILLed mid-step, two tokens that
# cannot see each other's resources, an experiment resumed after kill -9.
add_test(NAME drcd_robustness
         COMMAND ${PROJECT_SOURCE_DIR}/tests/drcd_robustness_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_robustness PROPERTIES TIMEOUT 600)

# The store at its limits: a keyed step repeated after kill -9, per-token
# quotas, a full disk (a tmpfs filled; skipped without root), a deleted lock.
add_test(NAME drcd_store
         COMMAND ${PROJECT_SOURCE_DIR}/tests/drcd_store_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_store PROPERTIES TIMEOUT 600)

# The DDS endpoint: drcd and the drc-dds plant client as two processes on
# loopback; closed loop over DDS = in process, tightening over DDS = HTTP,
# bad data, an unknown controller, a hostile seq 2^64-1 then an HTTP reset,
# oversized x from a peer without the IDL bounds, drcd restarted under a
# running client.
add_test(NAME drcd_dds
         COMMAND ${PROJECT_SOURCE_DIR}/tests/drcd_dds_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_dds PROPERTIES TIMEOUT 600)

# Every curl command of the README's "The daemon" section, read from the
# README itself, runs against a drcd and must answer as the README says.
add_test(NAME readme_curl
         COMMAND ${PROJECT_SOURCE_DIR}/tests/readme_curl_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(readme_curl PROPERTIES TIMEOUT 600)

# A DDS peer whose StateMeasurement has SPEC section 4's unbounded x, for
# drcd_dds's oversized samples (it links no drc library: same type names).
idlc_generate(TARGET drc_spec_state_idl FILES dds/spec_state_measurement.idl)
add_executable(unbounded_state_publisher dds/unbounded_state_publisher.cc)
target_link_libraries(unbounded_state_publisher PRIVATE drc_spec_state_idl CycloneDDS::ddsc)
target_include_directories(unbounded_state_publisher PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

# Hostile requests (issue 10): several hundred malformed, oversized and
# extreme requests, generated from examples/ and the limits, against a real
# drcd child on 127.0.0.1:0; every answer a 4xx problem naming the field, a
# 2xx for valid input, never a 5xx, and drcd's RSS back near its baseline.
add_executable(hostile_requests_test
               hostile/hostile_requests_test.cc hostile/hostile_cases.cc hostile/hostile_checks.cc
               hostile/hostile_limits.cc hostile/hostile_mutations.cc hostile/raw_http.cc)
target_include_directories(hostile_requests_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hostile_requests_test PRIVATE drc_bench_process nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(hostile_requests_test PRIVATE DRC_DRCD_PATH="$<TARGET_FILE:drcd>"
                                                         DRC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(hostile_requests_test drcd)
add_test(NAME hostile_requests COMMAND hostile_requests_test)
set_tests_properties(hostile_requests PROPERTIES TIMEOUT 300)

# Soak (issue 10): kill -9 of drcd while controllers step (then every
# acknowledged step = an uninterrupted twin's), 2x overload (200 within the
# deadline or 503 + Retry-After, flat RSS), slow clients while /healthz
# answers. The script's defaults are the issue's (50 kills, 60 s overload);
# ctest runs 50 kills bounded to 120 s, 30 s of overload and 20 s of slow
# clients: about 3-4 minutes on 2 cores.
add_executable(slow_clients hostile/slow_clients.cc)
add_test(NAME drcd_soak
         COMMAND ${PROJECT_SOURCE_DIR}/tests/soak_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(drcd_soak PROPERTIES TIMEOUT 600
                     ENVIRONMENT "SOAK_KILLS=50;SOAK_KILL_SECONDS=120;SOAK_OVERLOAD_SECONDS=30;SOAK_SLOW_SECONDS=20")

# The hostile suite's own rules and generator, on synthetic answers.
add_executable(hostile_checks_test hostile/hostile_checks_test.cc hostile/hostile_checks.cc
               hostile/hostile_mutations.cc hostile/raw_http.cc)
target_include_directories(hostile_checks_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hostile_checks_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
gtest_discover_tests(hostile_checks_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
