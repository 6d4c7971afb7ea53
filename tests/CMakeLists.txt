# Tests, in layers (labels): unit, golden, pty, e2e, fuzz (corpus replay, or libFuzzer runs in
# the clang build), bench (a tiny run of each benchmark), tsan (run by ./setup.sh tsan).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(cavemap_test_support STATIC
  support/api_test_client.cpp
  support/daemon_process.cpp
  support/line_driver.cpp
  support/map_contents.cpp
  support/pool_scene.cpp
  support/survey_daemon.cpp
  support/test_support.cpp
  support/trajectories.cpp
)
target_include_directories(cavemap_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cavemap_test_support PUBLIC cavemap::sim GTest::gtest)
target_compile_definitions(cavemap_test_support PRIVATE
  CAVEMAP_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  CAVEMAP_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cavemap_target_defaults(cavemap_test_support)

# A synthetic cave survey for the map's tests and benchmarks (tests/support/map_workload.hpp).
add_library(cavemap_map_workload STATIC support/map_workload.cpp)
target_include_directories(cavemap_map_workload PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cavemap_map_workload PUBLIC cavemap::mapping)
cavemap_target_defaults(cavemap_map_workload)

# Synthetic tunnels with known walls for wall filling's tests and benchmark.
add_library(cavemap_fill_worlds STATIC support/fill_worlds.cpp)
target_include_directories(cavemap_fill_worlds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cavemap_fill_worlds PUBLIC cavemap::mapping)
cavemap_target_defaults(cavemap_fill_worlds)

# The localisation filter on a simulated survey, for its benchmark and tests.
add_library(cavemap_localise_run STATIC support/localise_run.cpp)
target_include_directories(cavemap_localise_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cavemap_localise_run PUBLIC cavemap::sim)
cavemap_target_defaults(cavemap_localise_run)

# Reading an acquisition log back and checking it (three test executables; compiled once).
add_library(cavemap_mcap_check STATIC acqlog_support/mcap_check.cpp)
target_include_directories(cavemap_mcap_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/acqlog_support)
target_link_libraries(cavemap_mcap_check PUBLIC cavemap_test_support)
cavemap_target_defaults(cavemap_mcap_check)

# Test executables that carry the "tsan" label; `./setup.sh tsan` builds just these.
add_custom_target(tsan-tests)

# cavemap_add_gtest(<name> LABEL <label>[;tsan] SOURCES ... [LIBS ...] [TIMEOUT s] [WHOLE])
# WHOLE: one ctest entry for the whole executable instead of one per test case, for suites
# whose cases share one expensive run (SetUpTestSuite runs once per process).
function(cavemap_add_gtest name)
  cmake_parse_arguments(T "WHOLE" "TIMEOUT" "LABEL;SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 60)
  endif()
  add_executable(${name} ${T_SOURCES})
  if("tsan" IN_LIST T_LABEL)
    add_dependencies(tsan-tests ${name})
  endif()
  target_link_libraries(${name} PRIVATE cavemap_test_support GTest::gtest_main ${T_LIBS})
  cavemap_target_defaults(${name})
  if(T_WHOLE)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${T_LABEL}")
    return()
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT ${T_TIMEOUT})
  # Labels are set by a script of our own, run by ctest after the discovered tests are defined:
  # gtest_discover_tests flattens PROPERTIES, so a list of labels ("unit;tsan") lost every label
  # but the first, and `ctest -L tsan` found nothing.
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${labels_file}
    "foreach(t IN LISTS ${name}_TESTS)\n"
    "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${T_LABEL}\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()

# cavemap_add_fuzzer(<name> SOURCES ... LIBS ...): a libFuzzer target in the clang build (run
# for CAVEMAP_FUZZ_SECONDS as a test), and everywhere a replay of its seed corpus
# (tests/fuzz/corpus/<name>/), so every build proves the target still builds and runs.
set(CAVEMAP_FUZZ_SECONDS 10 CACHE STRING "seconds per fuzz target in the fuzz test")
function(cavemap_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${name})
  if(CAVEMAP_BUILD_FUZZERS)
    add_executable(${name} ${F_SOURCES})
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    cavemap_target_defaults(${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_test(NAME fuzz.${name}
      COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzzer.sh $<TARGET_FILE:${name}> ${corpus}
              ${CAVEMAP_FUZZ_SECONDS})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz
      TIMEOUT 600 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  else()
    add_executable(${name} ${F_SOURCES} ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    cavemap_target_defaults(${name})
    add_test(NAME fuzz.${name}.corpus COMMAND ${name} ${corpus})
    set_tests_properties(fuzz.${name}.corpus PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
endfunction()

add_subdirectory(unit)
add_subdirectory(pty)
add_subdirectory(e2e)
add_subdirectory(golden)
add_subdirectory(fuzz)
add_subdirectory(bench)
add_subdirectory(install)

# Comments and docs cite only what a clone has (docs/, never notes outside the repository).
add_test(NAME docs.no_outside_references
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_doc_refs.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.no_outside_references PROPERTIES LABELS unit TIMEOUT 10)
