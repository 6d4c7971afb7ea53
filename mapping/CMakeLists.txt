# cavemap::mapping — pose estimation, beam model, occupancy map, wall filling, map I/O and
# exports. No Asio, no drivers.
add_library(cavemap_mapping
  src/placed_ray.cpp
  # pose estimation (docs/pose.md)
  src/pose/local_frame.cpp
  src/pose/pose_config.cpp
  src/pose/pose_estimator.cpp
  src/pose/pose_pipeline.cpp
  src/pose/sonar_geometry.cpp
)
add_library(cavemap::mapping ALIAS cavemap_mapping)
target_include_directories(cavemap_mapping PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_mapping PUBLIC cavemap::protocol PRIVATE PkgConfig::GEOGRAPHICLIB)
cavemap_target_defaults(cavemap_mapping)
