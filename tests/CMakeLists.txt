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
