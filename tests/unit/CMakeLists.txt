cavemap_add_gtest(test_protocol_common LABEL unit
  SOURCES test_bytes.cpp test_config_reader.cpp test_stream_decoder.cpp test_record_json.cpp
          test_log.cpp test_write_queue.cpp test_enum_names.cpp)
cavemap_add_gtest(test_drivers_unit LABEL unit
  SOURCES test_bus.cpp test_device_config.cpp)
cavemap_add_gtest(test_daemon_config LABEL unit
  SOURCES test_daemon_config.cpp test_config_keys.cpp test_watch_hub.cpp test_api_request.cpp
          LIBS cavemap::daemon)
cavemap_add_gtest(test_acqlog_unit LABEL unit
  SOURCES test_mcap.cpp test_record_schemas.cpp test_acqlog_config.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_nmea LABEL unit
  SOURCES test_nmea_framer.cpp test_nmea_decoder.cpp test_gpsd_json.cpp
          test_nmea_position_report.cpp)
# The ROV's position as NMEA 0183 (docs/georeferencing.md): config, TCP, pty and serial outputs.
cavemap_add_gtest(test_nmea_output LABEL unit SOURCES test_nmea_output.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_usb_discovery LABEL unit SOURCES test_usb_discovery.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_seanet LABEL unit
  SOURCES test_seanet_framer.cpp test_seanet_commands.cpp test_seanet_decoder.cpp
          test_seanet_head_params.cpp test_seanet_v4log.cpp test_seanet_driver.cpp
          test_seanet_golden_data.cpp test_seanet_sim.cpp test_seanet_config.cpp
  LIBS cavemap::daemon)
# Pose estimation (docs/pose.md): mapping-level tests, and the component with cavemapd's config.
cavemap_add_gtest(test_pose LABEL unit
  SOURCES test_pose_series.cpp test_pose_frame.cpp test_pose_estimator.cpp
          test_head_geometry.cpp test_pose_pipeline.cpp
  LIBS cavemap::mapping PkgConfig::GEOGRAPHICLIB)
cavemap_add_gtest(test_pose_daemon LABEL unit
  SOURCES test_pose_config.cpp test_pose_component.cpp
  LIBS cavemap::daemon PkgConfig::GEOGRAPHICLIB)
cavemap_add_gtest(test_videoray_unit LABEL unit
  SOURCES test_videoray_pro3.cpp test_videoray_pro4.cpp test_videoray_driver_config.cpp
  LIBS cavemap::daemon)
cavemap_add_gtest(test_map LABEL unit
  SOURCES test_map_log_odds.cpp test_map_octree.cpp test_map_sharing.cpp test_map_beam.cpp
          test_map_file.cpp test_placed_ray_codec.cpp test_echo_detector.cpp test_fan_model.cpp
          test_ping_reader.cpp
  LIBS cavemap::mapping ZLIB::ZLIB)
find_package(octomap REQUIRED)  # a test-only baseline (Debian liboctomap-dev)
cavemap_add_gtest(test_map_octomap_parity LABEL unit
  SOURCES test_map_octomap_parity.cpp LIBS cavemap::mapping cavemap_map_workload octomap)
cavemap_add_gtest(test_map_concurrency LABEL "unit;tsan"
  SOURCES test_map_concurrency.cpp LIBS cavemap::mapping cavemap_map_workload TIMEOUT 300)
cavemap_add_gtest(test_map_worker LABEL "unit;tsan"
  SOURCES test_map_worker.cpp test_publish_policy.cpp LIBS cavemap::daemon cavemap_map_workload
  TIMEOUT 120)
cavemap_add_gtest(test_world LABEL unit TIMEOUT 120
  SOURCES test_world_geometry.cpp test_world_echo.cpp test_world_accuracy.cpp
          test_world_survey.cpp test_world_sonar.cpp test_visibility.cpp)
cavemap_add_gtest(test_wall_fill LABEL unit
  SOURCES test_wall_fill.cpp LIBS cavemap::mapping cavemap_fill_worlds TIMEOUT 120)
cavemap_add_gtest(test_fill_service LABEL "unit;tsan"
  SOURCES test_fill_service.cpp LIBS cavemap::daemon cavemap_fill_worlds TIMEOUT 120)
# Slices and exports; the OctoMap files are loaded back with liboctomap-dev.
cavemap_add_gtest(test_map_slice_export LABEL unit
  SOURCES test_map_slice.cpp test_map_export.cpp LIBS cavemap::mapping octomap)
# The map in UTM (docs/georeferencing.md): frame, rasters, plan view, PLY/XYZ.
cavemap_add_gtest(test_georef LABEL unit SOURCES test_georef.cpp LIBS cavemap::mapping)
cavemap_add_gtest(test_map_api LABEL "unit;tsan"
  SOURCES test_map_api.cpp LIBS cavemap::daemon cavemap_map_workload octomap PNG::PNG TIMEOUT 180)
add_dependencies(test_map_api cavemap)  # the CLI tests run the built cavemap
# The live viewer's frames, Foxglove messages, file table, live model and configuration.
cavemap_add_gtest(test_viewer LABEL unit SOURCES test_viewer.cpp LIBS cavemap::daemon)
# Localisation against the map (docs/localisation.md).
# The localiser's tests run a particle filter of 100 maps over hundreds of pings: about 10 s,
# but 6.5 min under AddressSanitizer, more than the CI budget can carry. `./setup.sh sanitize`
# leaves the label slow_under_sanitizers out (docs/testing.md, "Sanitizers").
cavemap_add_gtest(test_localise LABEL unit slow_under_sanitizers SOURCES test_localise.cpp
                  LIBS cavemap::mapping)
# The filter on its own thread in cavemapd: threads, so TSan runs it too.
cavemap_add_gtest(test_live_localiser LABEL "unit;tsan" SOURCES test_live_localiser.cpp
                  LIBS cavemap::daemon)
