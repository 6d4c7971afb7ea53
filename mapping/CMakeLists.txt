# cavemap::mapping — pose estimation, beam model, occupancy map, wall filling, map I/O and
# exports. No Asio, no drivers.
add_library(cavemap_mapping
  src/delay_window.cpp
  # the thread that reads map snapshots off the event loop (API queries, fills, the viewer)
  src/work_thread.cpp
  src/placed_ray.cpp
  src/placed_ray_codec.cpp
  # pose estimation (docs/pose.md)
  src/pose/local_frame.cpp
  src/pose/pose_config.cpp
  src/pose/pose_estimator.cpp
  src/pose/pose_pipeline.cpp
  # Localisation against the map (docs/localisation.md).
  src/localise/localise_config.cpp
  src/localise/localiser.cpp
  src/localise/localiser_kalman.cpp
  src/localise/localiser_scan.cpp
  src/localise/ping_likelihood.cpp
  src/localise/pose_offset.cpp
  src/localise/scan_graph.cpp
  src/localise/scan_match.cpp
  src/localise/scan_segmenter.cpp
  # The map core: octree, array baseline, beam model, map files, ray placement.
  src/beam_model.cpp
  src/sonar_model.cpp
  src/head_geometry.cpp
  src/echo_detector.cpp
  src/ping_reader.cpp
  src/fan_model.cpp
  src/dense_array_map.cpp
  src/map_builder.cpp
  src/map_config.cpp
  src/map_file.cpp
  src/map_params_json.cpp
  # Slices and exports.
  src/map_export.cpp
  # Georeferenced exports (docs/georeferencing.md).
  src/geo/plan_view.cpp
  src/geo/projected_frame.cpp
  src/geo/projected_raster.cpp
  src/map_slice.cpp
  src/octree_map.cpp
  src/ray_source.cpp
  # Wall filling.
  src/fan_config.cpp
  src/fill_config.cpp
  src/fill_layer.cpp
  src/tunnel_direction.cpp
  src/wall_fill.cpp
)
add_library(cavemap::mapping ALIAS cavemap_mapping)
target_include_directories(cavemap_mapping PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_mapping PUBLIC cavemap::protocol PRIVATE PkgConfig::GEOGRAPHICLIB)
target_link_libraries(cavemap_mapping PRIVATE ZLIB::ZLIB)  # map file checksums and deflate
cavemap_target_defaults(cavemap_mapping)
if(CAVEMAP_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Debug")
  # The map's integration is what the daemon's map worker spends its time on. Unoptimised under
  # the sanitizers it took about 10 ms a ray with the fan model and fell seconds behind the
  # simulated sonar, so the e2e tests measured a daemon that cannot keep up. -O1, still
  # instrumented, as AddressSanitizer's documentation advises; the rest of the tree stays -O0,
  # which compiles in about half the time (docs/testing.md, "Sanitizers").
  target_compile_options(cavemap_mapping PRIVATE -O1 -fno-optimize-sibling-calls)
endif()
