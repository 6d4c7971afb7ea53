# Benchmarks: not tests. cavemap-bench prints each benchmark's figures and its ratio to a
# baseline measured in the same run; CI only runs it on a tiny input (label "bench").
# Add a benchmark: a file with CAVEMAP_BENCH(name) { ... }, listed below.
if(NOT CAVEMAP_BUILD_BENCHMARKS)
  return()
endif()
find_package(octomap REQUIRED)  # the map benchmarks' baseline (Debian liboctomap-dev)
add_executable(cavemap-bench
  bench_acqlog.cpp
  bench_main.cpp
  bench_nmea.cpp
  bench_seanet.cpp
  bench_self.cpp
  bench_pose.cpp
  bench_videoray.cpp
  # The map.
  bench_map_copy.cpp
  bench_map_particles.cpp
  bench_map_update.cpp
  map_bench_support.cpp
  bench_world.cpp
  # Wall filling.
  bench_fill.cpp
  # The map's API.
  bench_map_api.cpp
  bench_live_delay.cpp
  bench_survey_accuracy.cpp
  # Georeferenced exports (docs/georeferencing.md).
  bench_georef.cpp
  # The live viewer.
  bench_viewer.cpp
  # Localisation against the map (docs/localisation.md).
  bench_localise.cpp
)
target_link_libraries(cavemap-bench PRIVATE cavemap_test_support CLI11::CLI11
  cavemap::mapping PkgConfig::GEOGRAPHICLIB)
target_link_libraries(cavemap-bench PRIVATE cavemap::daemon)
target_link_libraries(cavemap-bench PRIVATE cavemap_map_workload octomap)
target_link_libraries(cavemap-bench PRIVATE cavemap_fill_worlds)
target_link_libraries(cavemap-bench PRIVATE cavemap_localise_run)
cavemap_target_defaults(cavemap-bench)
# Its Beast client uses the implementation compiled once in cavemap::viewer.
set_source_files_properties(bench_viewer.cpp PROPERTIES COMPILE_DEFINITIONS
  BOOST_BEAST_SEPARATE_COMPILATION)
add_test(NAME bench.tiny COMMAND cavemap-bench --tiny --json)
set_tests_properties(bench.tiny PROPERTIES LABELS bench TIMEOUT 300)
