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
