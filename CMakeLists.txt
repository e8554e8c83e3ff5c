cmake_minimum_required(VERSION 3.22)
project(drc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DRC_WERROR "Treat warnings as errors (on in CI)" OFF)
add_compile_options(-Wall -Wextra -Wpedantic)
if(DRC_WERROR)
  add_compile_options(-Werror)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(SQLite3 REQUIRED)
# libsvm (Debian libsvm-dev) ships neither a CMake config nor a .pc file.
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
add_library(drc_libsvm INTERFACE)
target_include_directories(drc_libsvm INTERFACE ${LIBSVM_INCLUDE_DIR})
target_link_libraries(drc_libsvm INTERFACE ${LIBSVM_LIBRARY})

enable_testing()
include(GoogleTest)

# Each layer folder is one library; its *_test.cc files form one test binary.
# drc_add_layer(NAME DIR DEPS...) globs DIR's sources (tests excluded).
function(drc_add_layer name dir)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cc)
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS ${dir}/*_test.cc)
  list(FILTER sources EXCLUDE REGEX "_test\\.cc$|/main\\.cc$")
  if(NOT sources)
    message(FATAL_ERROR "layer ${name}: no sources in ${dir}")
  endif()
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARGN})
  if(tests)
    add_executable(${name}_test ${tests})
    target_link_libraries(${name}_test PRIVATE ${name} GTest::gmock_main)
    target_compile_definitions(${name}_test PRIVATE
      DRC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
      DRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

drc_add_layer(drc_solvers solvers Eigen3::Eigen PkgConfig::IPOPT drc_libsvm)
drc_add_layer(drc_api api drc_solvers nlohmann_json::nlohmann_json)
drc_add_layer(drc_core server/core drc_api)
drc_add_layer(drc_store server/store drc_solvers SQLite::SQLite3)

drc_add_layer(drc_cli clients/drc drc_core)
add_executable(drc clients/drc/main.cc)
target_link_libraries(drc PRIVATE drc_cli)

add_subdirectory(bench)
add_subdirectory(tests)
