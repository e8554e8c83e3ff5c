cmake_minimum_required(VERSION 3.22)
project(drc VERSION 0.1.0 LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The instruction-set level the code is compiled for (-march): by default the
# level of the machine that configures the build (x86-64-v3 where it has
# AVX2 and FMA: the interior-point QP's dense factorization kernels run 1.3x
# faster than on the baseline), so scripts/setup.sh builds what its machine
# runs. Set it for a binary meant for other machines (x86-64 runs on every
# 64-bit PC); drcd, drc and drc-dds refuse, naming the extensions, a
# processor that lacks what they were built for (common/start_check/).
# Empty: the compiler's default.
set(drc_x86_64 FALSE)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(drc_x86_64 TRUE)
endif()
if(drc_x86_64)
  set(drc_default_cpu x86-64)
  if(EXISTS /proc/cpuinfo)
    file(STRINGS /proc/cpuinfo drc_cpu_flags REGEX "^flags" LIMIT_COUNT 1)
    set(drc_cpu_flags "${drc_cpu_flags} ")
    set(drc_has_v2 TRUE)
    foreach(flag pni ssse3 sse4_1 sse4_2 popcnt cx16)
      if(NOT drc_cpu_flags MATCHES " ${flag} ")
        set(drc_has_v2 FALSE)
      endif()
    endforeach()
    set(drc_has_v3 ${drc_has_v2})
    foreach(flag avx avx2 fma bmi1 bmi2 f16c movbe)
      if(NOT drc_cpu_flags MATCHES " ${flag} ")
        set(drc_has_v3 FALSE)
      endif()
    endforeach()
    if(drc_has_v3)
      set(drc_default_cpu x86-64-v3)
    elseif(drc_has_v2)
      set(drc_default_cpu x86-64-v2)
    endif()
  endif()
else()
  set(drc_default_cpu "")
endif()
set(DRC_CPU "${drc_default_cpu}" CACHE STRING "Instruction-set level to compile for (-march), e.g. x86-64, x86-64-v3")
if(DRC_CPU)
  message(STATUS "drc: compiling for -march=${DRC_CPU}")
  add_compile_options(-march=${DRC_CPU})
  # No contraction of a * b + c into one FMA behind the code's back: drc's
  # own arithmetic rounds as written, the same on every level (and the
  # hand-written derivatives stay bit-identical to the automatic ones).
  # Eigen's kernels still use FMA where they ask for it.
  add_compile_options(-ffp-contract=off)
  # GCC 12 takes Eigen's 256-bit loads of 2- and 3-vectors, on paths its
  # run-time size checks never take, for reads past the end.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT DRC_CPU MATCHES "^x86-64(-v2)?$")
    add_compile_options(-Wno-array-bounds)
  endif()
endif()

option(DRC_WERROR "Treat warnings as errors (on in CI)" OFF)
add_compile_options(-Wall -Wextra -Wpedantic)
if(DRC_WERROR)
  add_compile_options(-Werror)
endif()

# Sanitizer and fuzzing builds (scripts/test.sh and scripts/fuzz.sh use the
# directory build-sanitize): every target, tests and drcd included, with
# AddressSanitizer and UndefinedBehaviorSanitizer, where any undefined
# behaviour aborts. DRC_FUZZ also instruments every library for libFuzzer's
# coverage and builds the fuzz targets of fuzz/targets (clang only).
option(DRC_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(DRC_FUZZ "Build the libFuzzer targets in fuzz/targets (clang; implies DRC_SANITIZE)" OFF)
if(DRC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DRC_FUZZ needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
  endif()
  set(DRC_SANITIZE ON CACHE BOOL "Build with -fsanitize=address,undefined" FORCE)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DRC_SANITIZE)
  # -O1 keeps the instrumented tests fast enough while stack traces stay exact;
  # line tables are all a sanitizer report needs, and compile far faster than -g.
  add_compile_options(-O1 -gline-tables-only -fno-omit-frame-pointer
                      -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The runtimes' default options and leak suppressions, linked into every
  # executable (an object library's objects go into each target linking it).
  add_library(drc_sanitizer_options OBJECT fuzz/sanitizer/sanitizer_options.cc)
  link_libraries(drc_sanitizer_options)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)
find_package(CycloneDDS REQUIRED)
# Command-line flags of drcd, drc and drc-dds (header-only; common/command_line.h).
find_package(CLI11 2.1 REQUIRED)
# libsvm (Debian libsvm-dev) ships neither a CMake config nor a .pc file.
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
add_library(drc_libsvm INTERFACE)
target_include_directories(drc_libsvm INTERFACE ${LIBSVM_INCLUDE_DIR})
target_link_libraries(drc_libsvm INTERFACE ${LIBSVM_LIBRARY})

enable_testing()
include(GoogleTest)

# Each layer folder is one library; its *_test.cc files form one test binary.
# drc_add_layer(NAME DIR DEPS... [EXCLUDE SUBDIR...]) globs DIR's sources
# (tests excluded), minus SUBDIRs that are layers of their own.
function(drc_add_layer name dir)
  cmake_parse_arguments(PARSE_ARGV 2 LAYER "" "" "EXCLUDE")
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cc)
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS ${dir}/*_test.cc)
  list(FILTER sources EXCLUDE REGEX "_test\\.cc$|/main\\.cc$")
  foreach(excluded ${LAYER_EXCLUDE})
    list(FILTER sources EXCLUDE REGEX "/${excluded}/")
    list(FILTER tests EXCLUDE REGEX "/${excluded}/")
  endforeach()
  if(NOT sources)
    message(FATAL_ERROR "layer ${name}: no sources in ${dir}")
  endif()
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${LAYER_UNPARSED_ARGUMENTS})
  if(tests)
    add_executable(${name}_test ${tests})
    target_link_libraries(${name}_test PRIVATE ${name} GTest::gmock_main)
    target_compile_definitions(${name}_test PRIVATE
      DRC_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/bench/data"
      DRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

# Bottom to top; each line is one folder and the layers it may use.
drc_add_layer(drc_common common nlohmann_json::nlohmann_json CLI11::CLI11 EXCLUDE start_check)
# The start check and the functions it calls run before the processor is
# known to have DRC_CPU's extensions: they are compiled for the baseline.
add_library(drc_start_check OBJECT common/start_check/instruction_set_check.cc)
target_link_libraries(drc_start_check PUBLIC drc_common)
if(DRC_CPU AND drc_x86_64)
  set_source_files_properties(common/instruction_sets.cc common/start_check/instruction_set_check.cc
                              PROPERTIES COMPILE_OPTIONS -march=x86-64)
endif()
drc_add_layer(drc_solvers_common solvers/common drc_common Eigen3::Eigen)
drc_add_layer(drc_solvers_kernel solvers/kernel drc_solvers_common)
drc_add_layer(drc_solvers_nlp solvers/nlp drc_solvers_common PkgConfig::IPOPT)
drc_add_layer(drc_solvers_qp solvers/qp drc_solvers_common)
drc_add_layer(drc_solvers_sqp solvers/sqp drc_solvers_nlp drc_solvers_qp)
drc_add_layer(drc_solvers_backend solvers/backend drc_solvers_sqp)
drc_add_layer(drc_solvers_constraints solvers/constraints drc_solvers_common)
drc_add_layer(drc_solvers_learning solvers/learning drc_solvers_constraints drc_libsvm)
drc_add_layer(drc_solvers_robust solvers/robust drc_solvers_constraints drc_solvers_kernel drc_solvers_backend)
drc_add_layer(drc_solvers_program solvers/program drc_solvers_robust drc_solvers_backend)
drc_add_layer(drc_solvers_mpc solvers/mpc drc_solvers_program)
drc_add_layer(drc_api api drc_solvers_mpc EXCLUDE api/dds)
# The DDS contract: api/drc.idl compiled by Cyclone's idlc into C types,
# and their codec to the request model.
# The generated sources are compiled once, into drc_idl_types.
idlc_generate(TARGET drc_idl_generated FILES api/drc.idl)
add_library(drc_idl_types STATIC)
# The same contract under ROS 2's names (drcd --dds-naming ros2): the types
# rosidl generates from clients/ros2/drc's .msg files, final as ROS 2's are.
idlc_generate(TARGET drc_ros2_idl_generated FILES api/dds/ros2/drc_ros2.idl DEFAULT_EXTENSIBILITY final)
target_link_libraries(drc_idl_types PRIVATE drc_idl_generated drc_ros2_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(drc_idl_types PUBLIC ${PROJECT_BINARY_DIR})
drc_add_layer(drc_api_dds api/dds drc_api drc_idl_types CycloneDDS::ddsc)
# The loopback profile is one file, compiled in (drcd's and the clients'
# default) and shipped as is in the image (deploy/container/).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/api/dds/cyclonedds-loopback.xml)
file(READ ${PROJECT_SOURCE_DIR}/api/dds/cyclonedds-loopback.xml DRC_DDS_LOOPBACK_XML)
configure_file(api/dds/loopback_config.cc.in ${PROJECT_BINARY_DIR}/generated/loopback_config.cc @ONLY)
target_sources(drc_api_dds PRIVATE ${PROJECT_BINARY_DIR}/generated/loopback_config.cc)
# The transport-free operations: a request decoded, run on the solvers and
# its answer encoded; controllers built and stepped. drcd and drc both run them.
drc_add_layer(drc_operations operations drc_api)
# Two store backends: SQLite (embedded, the default) and PostgreSQL (libpq,
# Debian's libpq-dev), for replicas sharing one database.
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
drc_add_layer(drc_store server/store drc_common SQLite::SQLite3 PkgConfig::LIBPQ)
drc_add_layer(drc_pool server/pool drc_common Threads::Threads)
add_executable(pool_test_worker server/pool/testdata/main.cc)
target_link_libraries(pool_test_worker PRIVATE drc_pool)
target_compile_definitions(drc_pool_test PRIVATE DRC_POOL_TEST_WORKER="$<TARGET_FILE:pool_test_worker>")
add_dependencies(drc_pool_test pool_test_worker)
drc_add_layer(drc_http server/http drc_common PkgConfig::HTTPLIB OpenSSL::Crypto Threads::Threads)
drc_add_layer(drc_dds server/dds drc_api_dds Threads::Threads)
# The web view and /docs (web/manifest.txt): every listed file is read into
# the binary by the assembler (.incbin), so drcd serves them from memory.
# The npm files among them come from `npm ci` (scripts/setup.sh runs it).
drc_add_layer(drc_web server/web drc_http)
set(DRC_WEB_MANIFEST ${PROJECT_SOURCE_DIR}/web/manifest.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DRC_WEB_MANIFEST})
file(STRINGS ${DRC_WEB_MANIFEST} drc_web_manifest_lines)
set(drc_web_index 0)
set(drc_web_assembly "# Generated by CMake from web/manifest.txt; do not edit.\n\t.section .rodata\n")
set(DRC_WEB_ASSET_DECLARATIONS "")
set(DRC_WEB_ASSET_ENTRIES "")
set(drc_web_files "")
foreach(line IN LISTS drc_web_manifest_lines)
  string(STRIP "${line}" line)
  if(line STREQUAL "" OR line MATCHES "^#")
    continue()
  endif()
  if(NOT line MATCHES "^(/[^ \t]*)[ \t]+([^ \t]+)$")
    message(FATAL_ERROR "web/manifest.txt: '${line}' is not '<url-path> <source path>'")
  endif()
  set(url ${CMAKE_MATCH_1})
  set(file ${PROJECT_SOURCE_DIR}/${CMAKE_MATCH_2})
  if(NOT EXISTS ${file})
    message(FATAL_ERROR "web/manifest.txt lists ${CMAKE_MATCH_2}, which does not exist"
                        " (the node_modules/ files come from `npm ci`, which scripts/setup.sh runs)")
  endif()
  get_filename_component(name ${file} NAME)
  string(REGEX MATCH "\\.[A-Za-z0-9]+$" extension "${name}")
  set(symbol drc_web_asset_${drc_web_index})
  string(APPEND drc_web_assembly
         "\t.global ${symbol}_begin\n\t.global ${symbol}_end\n\t.balign 16\n${symbol}_begin:\n"
         "\t.incbin \"${file}\"\n${symbol}_end:\n\t.byte 0\n")
  string(APPEND DRC_WEB_ASSET_DECLARATIONS
         "extern \"C\" const char ${symbol}_begin[];\nextern \"C\" const char ${symbol}_end[];\n")
  string(APPEND DRC_WEB_ASSET_ENTRIES
         "      {\"${url}\", ContentTypeForName(\"${extension}\"), {${symbol}_begin, static_cast<std::size_t>(${symbol}_end - ${symbol}_begin)}},\n")
  list(APPEND drc_web_files ${file})
  math(EXPR drc_web_index "${drc_web_index} + 1")
endforeach()
if(drc_web_index EQUAL 0)
  message(FATAL_ERROR "web/manifest.txt lists no files")
endif()
set(DRC_WEB_ASSET_COUNT ${drc_web_index})
string(APPEND drc_web_assembly "\t.section .note.GNU-stack,\"\",@progbits\n")
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/web_assets.S CONTENT "${drc_web_assembly}" @ONLY)
configure_file(server/web/web_assets_table.cc.in ${PROJECT_BINARY_DIR}/generated/web_assets_table.cc @ONLY)
target_sources(drc_web PRIVATE ${PROJECT_BINARY_DIR}/generated/web_assets.S
                               ${PROJECT_BINARY_DIR}/generated/web_assets_table.cc)
# An edited page or an upgraded npm file re-embeds at the next build.
set_source_files_properties(${PROJECT_BINARY_DIR}/generated/web_assets.S PROPERTIES OBJECT_DEPENDS "${drc_web_files}")
# drcd tells systemd when it is ready and when it stops (sd_notify;
# server/daemon/service_notifier.h): Debian's libsystemd-dev.
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
drc_add_layer(drc_daemon server/daemon drc_operations drc_store drc_pool drc_http drc_dds drc_web PkgConfig::LIBSYSTEMD)
# drcd serves its contract from memory: api/openapi.yaml compiled in.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/api/openapi.yaml)
file(READ ${PROJECT_SOURCE_DIR}/api/openapi.yaml DRC_OPENAPI_YAML)
configure_file(server/daemon/openapi_document.cc.in ${PROJECT_BINARY_DIR}/generated/openapi_document.cc @ONLY)
target_sources(drc_daemon PRIVATE ${PROJECT_BINARY_DIR}/generated/openapi_document.cc)
# The contract is one literal longer than the 64 KiB clang's -Wpedantic warns about.
set_source_files_properties(${PROJECT_BINARY_DIR}/generated/openapi_document.cc PROPERTIES
                            COMPILE_OPTIONS -Wno-overlength-strings)
add_executable(drcd server/daemon/main.cc)
target_link_libraries(drcd PRIVATE drc_daemon drc_start_check)
# The registry's tests run real solver workers: drcd --worker.
target_compile_definitions(drc_daemon_test PRIVATE DRC_DRCD="$<TARGET_FILE:drcd>")
add_dependencies(drc_daemon_test drcd)

# The fuzzing contracts (fuzz/, tested in every build) and, with DRC_FUZZ,
# the libFuzzer targets over them.
drc_add_layer(drc_fuzz fuzz drc_api_dds drc_operations drc_pool drc_http EXCLUDE targets sanitizer regressions)
if(DRC_FUZZ)
  add_subdirectory(fuzz/targets)
endif()

drc_add_layer(drc_http_client clients/http drc_common PkgConfig::HTTPLIB)
drc_add_layer(drc_cli clients/drc drc_operations drc_http_client drc_solvers_learning)
add_executable(drc clients/drc/main.cc)
drc_add_layer(drc_dds_client clients/dds drc_operations drc_http_client drc_api_dds)
add_executable(drc-dds clients/dds/main.cc)
target_link_libraries(drc-dds PRIVATE drc_dds_client drc_start_check)
target_link_libraries(drc PRIVATE drc_cli drc_start_check)
# `cmake --install build` (prefix /usr/local): the three programs in
# /usr/local/bin, where deploy/systemd/drcd.service starts drcd.
install(TARGETS drcd drc drc-dds RUNTIME DESTINATION bin)

# The layers above, checked against every include of the tree (and the
# architecture's rules on top: clients never use server/, nothing below api/
# uses api/, the store, pool and HTTP layers link no solver).
add_test(NAME layering COMMAND ${PROJECT_SOURCE_DIR}/tests/layering_test.sh ${PROJECT_SOURCE_DIR})

add_subdirectory(bench)
add_subdirectory(tests)
