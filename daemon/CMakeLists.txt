# cavemap::daemon — cavemapd: config, event loop, wiring, API server, systemd notify.
add_library(cavemap_daemon
  src/acquisition_log.cpp
  src/acquisition_log_file.cpp
  src/api_server.cpp
  src/app.cpp
  src/config.cpp
  src/fill_service.cpp
  src/map_api.cpp
  src/map_worker.cpp
  src/ray_road.cpp
  src/publish_policy.cpp
  src/watch_hub.cpp
  src/notify.cpp
  src/usb_hotplug.cpp
  src/pose_component.cpp
  src/storage_guard.cpp
  src/pose_track_log.cpp
  # The localisation filter, live (docs/localisation.md).
  src/live_localiser.cpp
  src/localise_stage.cpp
  # The ROV's position as NMEA 0183 (docs/georeferencing.md).
  src/nmea_line_output.cpp
  src/nmea_output.cpp
  src/nmea_output_config.cpp
  src/nmea_server.cpp
  src/viewer_component.cpp
)
add_library(cavemap::daemon ALIAS cavemap_daemon)
target_include_directories(cavemap_daemon PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_daemon
  PUBLIC cavemap::drivers cavemap::mapping cavemap::viewer PkgConfig::SYSTEMD)
target_compile_definitions(cavemap_daemon PRIVATE CAVEMAP_VERSION="${PROJECT_VERSION}")
cavemap_target_defaults(cavemap_daemon)

add_executable(cavemapd src/main.cpp)
target_link_libraries(cavemapd PRIVATE cavemap::daemon CLI11::CLI11)
target_compile_definitions(cavemapd PRIVATE CAVEMAP_VERSION="${PROJECT_VERSION}")
cavemap_target_defaults(cavemapd)
install(TARGETS cavemapd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
