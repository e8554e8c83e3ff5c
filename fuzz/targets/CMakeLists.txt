# The libFuzzer targets (DRC_FUZZ=ON): one per contract of the drc_fuzz
# layer (fuzz/*_contract.h), and the tool that writes their seeds from
# examples/. scripts/fuzz.sh runs them; here ctest runs each over its seeds
# and over the inputs in fuzz/regressions/<target>/ that once found a bug.

add_executable(drc_fuzz_seeds seed_corpus_main.cc)
target_link_libraries(drc_fuzz_seeds PRIVATE drc_fuzz)

set(seed_directory ${PROJECT_BINARY_DIR}/fuzz-seeds)
add_test(NAME fuzz_seed_corpus COMMAND drc_fuzz_seeds ${PROJECT_SOURCE_DIR}/examples ${seed_directory})
set_tests_properties(fuzz_seed_corpus PROPERTIES FIXTURES_SETUP fuzz_seeds)

# Reconfigure when a regression input is added, so that its directory is passed.
file(GLOB_RECURSE regression_inputs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/regressions/*)
foreach(target expression json_decoders idl_codec frame http_application worker_message)
  add_executable(${target}_fuzzer ${target}_fuzzer.cc)
  target_link_libraries(${target}_fuzzer PRIVATE drc_fuzz)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
  set(inputs ${seed_directory}/${target})
  if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/${target})
    list(APPEND inputs ${PROJECT_SOURCE_DIR}/fuzz/regressions/${target})
  endif()
  # -runs=0: run every input once, no fuzzing.
  add_test(NAME fuzz_regressions_${target} COMMAND ${target}_fuzzer -runs=0 -timeout=60 ${inputs})
  set_tests_properties(fuzz_regressions_${target} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 600)
endforeach()
