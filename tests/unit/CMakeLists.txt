cavemap_add_gtest(test_protocol_common LABEL unit
  SOURCES test_bytes.cpp test_config_reader.cpp test_stream_decoder.cpp test_record_json.cpp
          test_log.cpp)
cavemap_add_gtest(test_drivers_unit LABEL unit
  SOURCES test_bus.cpp test_device_config.cpp)
cavemap_add_gtest(test_daemon_config LABEL unit
  SOURCES test_daemon_config.cpp test_watch_hub.cpp test_api_request.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_map LABEL unit
  SOURCES test_map_log_odds.cpp test_map_octree.cpp test_map_sharing.cpp test_map_beam.cpp
          test_map_file.cpp
  LIBS cavemap::mapping ZLIB::ZLIB)
find_package(octomap REQUIRED)  # a test-only baseline (Debian liboctomap-dev)
cavemap_add_gtest(test_map_octomap_parity LABEL unit
  SOURCES test_map_octomap_parity.cpp LIBS cavemap::mapping cavemap_map_workload octomap)
cavemap_add_gtest(test_map_concurrency LABEL "unit;tsan"
  SOURCES test_map_concurrency.cpp LIBS cavemap::mapping cavemap_map_workload TIMEOUT 300)
cavemap_add_gtest(test_map_worker LABEL "unit;tsan"
  SOURCES test_map_worker.cpp LIBS cavemap::daemon cavemap_map_workload TIMEOUT 120)
# Slices and exports (issue 10); the OctoMap files are loaded back with liboctomap-dev.
cavemap_add_gtest(test_map_slice_export LABEL unit
  SOURCES test_map_slice.cpp test_map_export.cpp LIBS cavemap::mapping octomap)
cavemap_add_gtest(test_map_api LABEL unit
  SOURCES test_map_api.cpp LIBS cavemap::daemon cavemap_map_workload octomap PNG::PNG TIMEOUT 180)
add_dependencies(test_map_api cavemap)  # the CLI tests run the built cavemap
