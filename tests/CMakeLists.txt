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
