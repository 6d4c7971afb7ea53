# tools/: the cavemap CLI and the simulated devices it shares with the tests.

# cavemap::sim — simulated devices on pseudo-terminals, and process helpers (tests use these too).
add_library(cavemap_sim
  sim/src/child_process.cpp
  sim/src/daemon_port.cpp
  sim/src/gps_receiver.cpp
  sim/src/smart_tether.cpp
  sim/src/uart_line.cpp
  sim/src/pty_endpoint.cpp
  sim/src/seanet_head.cpp
  sim/src/seanet_motor.cpp
  sim/src/seanet_ping.cpp
  sim/src/rov/faults.cpp
  sim/src/rov/trajectory.cpp
  sim/src/rov/videoray_cockpit_sim.cpp
  sim/src/rov/videoray_pro3_sim.cpp
  sim/src/rov/videoray_pro4_sim.cpp
)
add_library(cavemap::sim ALIAS cavemap_sim)
target_include_directories(cavemap_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/sim/include>)
target_link_libraries(cavemap_sim PUBLIC cavemap::drivers cavemap::mapping util
  PRIVATE PkgConfig::GEOGRAPHICLIB)
cavemap_target_defaults(cavemap_sim)
# Simulated worlds (ground truth), the sonar echo model, survey trajectories, map accuracy.
target_sources(cavemap_sim PRIVATE
  sim/src/world/accuracy.cpp
  sim/src/world/cave_world.cpp
  sim/src/world/echo_model.cpp
  sim/src/world/pool_world.cpp
  sim/src/world/survey.cpp
  sim/src/world/survey_devices.cpp
  sim/src/world/survey_feed.cpp
  sim/src/world/survey_run.cpp
  sim/src/world/map_accuracy.cpp
  sim/src/world/surveys.cpp
  sim/src/world/visibility.cpp
  sim/src/world/world.cpp
  sim/src/world/world_sonar.cpp
)
if(CAVEMAP_SANITIZE)
  # The simulated worlds are the tests' ground truth, not the code under test. Unoptimised under
  # the sanitizers, the echo model renders a ping in about 20 ms, the simulated head loses a
  # quarter of the pings a survey commands, and the survey test then measures the machine, not
  # the map. Still instrumented; only optimised (docs/testing.md, "Sanitizers").
  set_source_files_properties(
    sim/src/world/cave_world.cpp
    sim/src/world/echo_model.cpp
    sim/src/world/map_accuracy.cpp
    sim/src/world/pool_world.cpp
    sim/src/world/visibility.cpp
    sim/src/world/world.cpp
    sim/src/world/world_sonar.cpp
    TARGET_DIRECTORY cavemap_sim
    PROPERTIES COMPILE_OPTIONS -O2)
endif()

# cavemap::geo — the GIS exports through GDAL (docs/georeferencing.md): GeoTIFF, GeoJSON, KML,
# .prj. Only the cavemap tool links GDAL; cavemapd does not.
add_library(cavemap_geo
  src/geo/gdal_support.cpp
  src/geo/geometry_transform.cpp
  src/geo/georef_export.cpp
  src/geo/georef_options.cpp
  src/geo/geotiff.cpp
  src/geo/outline.cpp
  src/geo/vector_file.cpp
)
add_library(cavemap::geo ALIAS cavemap_geo)
target_include_directories(cavemap_geo PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
target_link_libraries(cavemap_geo PUBLIC cavemap::mapping GDAL::GDAL CLI11::CLI11)
cavemap_target_defaults(cavemap_geo)

add_executable(cavemap
  src/api_client.cpp
  src/cmd_decode.cpp
  src/cmd_demo.cpp
  src/cmd_import_v4log.cpp
  src/cmd_map.cpp
  # Localisation against the map, offline (docs/localisation.md).
  src/log_records.cpp
  src/map_localise.cpp
  src/map_refine.cpp
  src/cmd_fill.cpp
  src/cmd_status.cpp
  src/cmd_log.cpp
  src/cmd_replay.cpp
  src/cmd_sim.cpp
  src/log_time.cpp
  src/densest_layer.cpp
  src/mapped_file.cpp
  src/cmd_watch.cpp
  src/main.cpp
  # Slices and exports.
  src/cmd_export.cpp
  src/cmd_slice.cpp
  src/map_source.cpp
  src/png_image.cpp
  src/progress.cpp
  src/slice_output.cpp
  # Tracks for GIS (docs/georeferencing.md).
  src/cmd_track.cpp
  src/track_log.cpp
  src/cmd_view.cpp
)
target_link_libraries(cavemap PRIVATE cavemap::sim cavemap::geo cavemap::viewer CLI11::CLI11
  PNG::PNG)
# The recorded config is read as cavemapd reads it (`cavemap map --localise`).
target_link_libraries(cavemap PRIVATE cavemap::daemon)
target_compile_definitions(cavemap PRIVATE
  CAVEMAP_VERSION="${PROJECT_VERSION}"
  CAVEMAP_SAMPLE_CONFIG_SOURCE="${PROJECT_SOURCE_DIR}/systemd/cavemapd.sample.json"
  CAVEMAP_SAMPLE_CONFIG_INSTALLED="${CMAKE_INSTALL_FULL_DOCDIR}/cavemapd.sample.json")
cavemap_target_defaults(cavemap)
install(TARGETS cavemap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
