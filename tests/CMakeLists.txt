# Cross-layer tests (CLI, contracts) live here; unit tests sit beside their code.

# Every example request in examples/ (the README's worked examples) runs
# through the drc command and must answer with its key field.
foreach(example scenario-count tighten-linear tighten-kernel solve mmd radius radius-bootstrap)
  string(REGEX REPLACE "-(linear|kernel|bootstrap)$" "" operation ${example})
  add_test(NAME readme_example_${example}
           COMMAND drc ${operation} ${PROJECT_SOURCE_DIR}/examples/${example}.json)
endforeach()
set_tests_properties(readme_example_scenario-count PROPERTIES PASS_REGULAR_EXPRESSION "\"exact\": 22")
set_tests_properties(readme_example_tighten-linear PROPERTIES PASS_REGULAR_EXPRESSION "\"b_tightened\": 2.662922")
set_tests_properties(readme_example_tighten-kernel PROPERTIES PASS_REGULAR_EXPRESSION "\"satisfied\": true")
set_tests_properties(readme_example_solve PROPERTIES PASS_REGULAR_EXPRESSION "\"status\": \"optimal\"")
set_tests_properties(readme_example_mmd PROPERTIES PASS_REGULAR_EXPRESSION "\"mmd2_unbiased\": 0.46593")
set_tests_properties(readme_example_radius PROPERTIES PASS_REGULAR_EXPRESSION "\"concentration\": 0.59128")
set_tests_properties(readme_example_radius-bootstrap PROPERTIES PASS_REGULAR_EXPRESSION "\"concentration\": 0.16253")

# drcd_script_test(NAME SCRIPT): the test NAME runs tests/SCRIPT with the
# build and source folders as its arguments, bounded to 600 s.
function(drcd_script_test name script)
  add_test(NAME ${name} COMMAND ${PROJECT_SOURCE_DIR}/tests/${script} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endfunction()

# drcd end to end on 127.0.0.1 (curl + jq): endpoints, errors, kill -9 and
# restart with a bit-identical next step, an experiment, SIGTERM.
drcd_script_test(drcd_end_to_end drcd_end_to_end.sh)

# The contract enforced: Spectral lints api/openapi.yaml, then drcd runs
# behind Prism's validating proxy and every endpoint is driven through it.
drcd_script_test(drcd_contract drcd_contract_test.sh)

# The API docs' rules (.spectral.yaml): every schema, property (nested
# too), parameter and header of api/openapi.yaml has a description, and a
# copy missing any one of them fails the lint at that path. Needs no build.
add_test(NAME openapi_descriptions
         COMMAND ${PROJECT_SOURCE_DIR}/tests/openapi_descriptions_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(openapi_descriptions PROPERTIES TIMEOUT 300 RESOURCE_LOCK drc_node_modules)

# Robustness on 127.0.0.1: a request deadline (504), a full queue (503 +
# Retry-After), a worker SIGKILLed mid-step, two tokens that cannot see each
# other's resources, an experiment resumed after kill -9.
drcd_script_test(drcd_robustness drcd_robustness_test.sh)

# The store at its limits: a keyed step repeated after kill -9, per-token
# quotas, a full disk (a tmpfs filled; skipped without root), a deleted lock.
drcd_script_test(drcd_store drcd_store_test.sh)

# Adaptive controllers: the radius and scenario source of every step, the
# same next step after kill -9, /metrics, an experiment's adaptation by step.
drcd_script_test(drcd_adaptation drcd_adaptation_test.sh)

# Controller event streams: stalled and vanished readers hold up no step,
# a reader that reads sees every step as answered, the stream limit's 503.
drcd_script_test(drcd_events drcd_events_test.sh)

# The kill -9 tests again with --durability process (no fsync per step):
# what an acknowledged step survives there is every process's death.
foreach(script_test drcd_end_to_end drcd_robustness drcd_store)
  set(script ${script_test}_test.sh)
  if(script_test STREQUAL "drcd_end_to_end")
    set(script drcd_end_to_end.sh)
  endif()
  drcd_script_test(${script_test}_process ${script})
  set_tests_properties(${script_test}_process PROPERTIES ENVIRONMENT "DRC_TEST_DURABILITY=process")
endforeach()

# The DDS endpoint: drcd and the drc-dds plant client as two processes on
# loopback; closed loop over DDS = in process, tightening over DDS = HTTP,
# bad data, an unknown controller, a hostile seq 2^64-1 then an HTTP reset,
# oversized x from a peer without the IDL bounds, drcd restarted under a
# running client.
drcd_script_test(drcd_dds drcd_dds_test.sh)

# deploy/'s image built on the bare Debian base and run with podman on
# 127.0.0.1: health, a read-only root and a non-root user, steps equal to
# the host's drcd, podman stop and a new container on the same volume.
# Alone (it compiles in its container), skipped without root.
drcd_script_test(deploy_image deploy_test.sh)
set_tests_properties(deploy_image PROPERTIES TIMEOUT 2400 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# Three replicas on one PostgreSQL server of the test's own (initdb,
# pg_ctl): steps through all three = in process, one DDS answer per
# measurement, kill -9 of a replica mid-stepping, 60 experiment runs with a
# replica killed halfway = one drcd's result, a PostgreSQL restart.
drcd_script_test(drcd_replicas drcd_replicas_test.sh)
set_tests_properties(drcd_replicas PROPERTIES SKIP_RETURN_CODE 77)

# deploy/k8s/ validated offline: every manifest against the Kubernetes API
# schemas (kubernetes-models, unknown fields refused) and drcd's rules (one
# replica, the image, the probes, CPU 2 and memory for the workers' RLIMIT_AS,
# the restrictive securityContext, the DRCD_* settings and their mounts);
# broken copies must be rejected with the message naming their fault.
add_test(NAME deploy_k8s_manifests
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/k8s_manifests_test.sh ${PROJECT_SOURCE_DIR})
# Both may run `npm ci` in the same node_modules: never at once.
set_tests_properties(deploy_k8s_manifests PROPERTIES TIMEOUT 300 RESOURCE_LOCK drc_node_modules)
set_tests_properties(drcd_contract PROPERTIES RESOURCE_LOCK drc_node_modules)

# deploy/haproxy/haproxy.cfg: haproxy -c with the replicas' variables, its
# rules (only connection failures retried, GET /readyz, timeout server past
# drcd's largest deadline), broken copies refused, and the config run on
# 127.0.0.1 in front of two stand-in replicas: balanced, a POST closed
# unanswered not resent, a replica out on 503, a killed one redispatched.
add_test(NAME deploy_haproxy_config
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/haproxy_config_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_haproxy_config PROPERTIES TIMEOUT 120)

# deploy/compose.yaml and deploy/compose-replicas.yaml: they parse, name
# only files that exist (secrets' files ignored by git) and services that
# exist, publish only loopback; broken copies refused. It reads the npm
# package yaml, which deploy_k8s_manifests installs.
add_test(NAME deploy_compose_files
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/compose_files_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_compose_files PROPERTIES TIMEOUT 120 RESOURCE_LOCK drc_node_modules
                     DEPENDS deploy_k8s_manifests)

# deploy/systemd/: the unit verified and scored (systemd-analyze verify,
# security --offline <= 1.0), broken copies caught, drcd.env against drcd's
# settings, drcd's system calls (strace) against the unit's filter and, as
# root where PID 1 is not systemd, the unit run by a private systemd:
# READY=1, the sandbox, restart, SIGTERM, tokens as a credential.
drcd_script_test(deploy_systemd_unit deploy/systemd_unit_test.sh)
set_tests_properties(deploy_systemd_unit PROPERTIES SKIP_RETURN_CODE 77)

# Every curl command of the README's "The daemon" section, read from the
# README itself, runs against a drcd and must answer as the README says.
drcd_script_test(readme_curl readme_curl_test.sh)

# The Python client (clients/python) pip-installed into a venv of Debian's
# python3 and its unittest suite run against a drcd with tokens: every
# endpoint, errors with their field, tokens, 503/connection retries, events,
# a closed loop equal to drc-dds --in-process, the example's PNG.
drcd_script_test(python_client python_client_test.sh)
set_tests_properties(python_client PROPERTIES TIMEOUT 400)

# The web view (/) and /docs in Debian's headless Chromium (playwright-core):
# the token form, a controller stepped over HTTP drawn step by step from its
# events, an experiment's progress to done with its result and trajectories,
# the API docs; no console error or failed request. Screenshots in
# test-artifacts/web/. It may run `npm ci`, like deploy_k8s_manifests: never at once.
drcd_script_test(web_view web_view_test.sh)
set_tests_properties(web_view PROPERTIES TIMEOUT 420 RESOURCE_LOCK drc_node_modules)

# A DDS peer whose StateMeasurement has an unbounded x (sequence<double>
# without drcd's bound), for drcd_dds's oversized samples (it links no drc
# library: same type names).
idlc_generate(TARGET drc_unbounded_state_idl FILES dds/unbounded_state_measurement.idl)
add_executable(unbounded_state_publisher dds/unbounded_state_publisher.cc)
target_link_libraries(unbounded_state_publisher PRIVATE drc_unbounded_state_idl CycloneDDS::ddsc)
target_include_directories(unbounded_state_publisher PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

# drcd --dds-naming ros2 against a peer that names, types and QoSes its
# reader and writer as a ROS 2 node with rmw_cyclonedds does (C, its own
# compilation of the ROS 2 IDL, no drc library): the match, the names it
# sees, a step equal to HTTP's; drc-dds plant --dds-naming ros2 equal to the
# in-process loop; each naming deaf to the other.
idlc_generate(TARGET drc_ros2_peer_idl FILES ${PROJECT_SOURCE_DIR}/api/dds/ros2/drc_ros2.idl DEFAULT_EXTENSIBILITY final)
add_executable(ros2_peer dds/ros2_peer.c)
target_link_libraries(ros2_peer PRIVATE drc_ros2_peer_idl CycloneDDS::ddsc)
target_include_directories(ros2_peer PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
drcd_script_test(drcd_ros2_naming drcd_ros2_naming_test.sh)

# Hostile requests: several hundred malformed, oversized and
# extreme requests, generated from examples/ and the limits, against a real
# drcd child on 127.0.0.1:0; every answer a 4xx problem naming the field, a
# 2xx for valid input, never a 5xx, and drcd's RSS back near its baseline.
add_executable(hostile_requests_test
               hostile/hostile_requests_test.cc hostile/hostile_cases.cc hostile/hostile_checks.cc
               hostile/hostile_limits.cc hostile/hostile_mutations.cc hostile/raw_http.cc)
target_include_directories(hostile_requests_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hostile_requests_test PRIVATE drc_bench_process drc_common nlohmann_json::nlohmann_json
                                                    GTest::gtest_main)
target_compile_definitions(hostile_requests_test PRIVATE DRC_DRCD_PATH="$<TARGET_FILE:drcd>"
                                                         DRC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(hostile_requests_test drcd)
add_test(NAME hostile_requests COMMAND hostile_requests_test)
set_tests_properties(hostile_requests PROPERTIES TIMEOUT 300)

# Soak: kill -9 of drcd while controllers step (then every
# acknowledged step = an uninterrupted twin's), 2x overload (200 within the
# deadline or 503 + Retry-After, flat RSS), slow clients while /healthz
# answers. The script's defaults are 50 kills and 60 s of overload;
# ctest runs 50 kills bounded to 120 s, 30 s of overload and 20 s of slow
# clients: about 3-4 minutes on 2 cores.
add_executable(slow_clients hostile/slow_clients.cc)
drcd_script_test(drcd_soak soak_test.sh)
set_tests_properties(drcd_soak PROPERTIES
                     ENVIRONMENT "SOAK_KILLS=50;SOAK_KILL_SECONDS=120;SOAK_OVERLOAD_SECONDS=30;SOAK_SLOW_SECONDS=20")

# The hostile suite's own rules and generator, on synthetic answers.
add_executable(hostile_checks_test hostile/hostile_checks_test.cc hostile/hostile_checks.cc
               hostile/hostile_mutations.cc hostile/raw_http.cc)
target_include_directories(hostile_checks_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hostile_checks_test PRIVATE drc_common nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main)
gtest_discover_tests(hostile_checks_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
