# tools/: the cavemap CLI and the simulated devices it shares with the tests.

# cavemap::sim — simulated devices on pseudo-terminals, and process helpers (tests use these too).
add_library(cavemap_sim
  sim/src/child_process.cpp
  sim/src/pty_endpoint.cpp
)
add_library(cavemap::sim ALIAS cavemap_sim)
target_include_directories(cavemap_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/sim/include>)
target_link_libraries(cavemap_sim PUBLIC cavemap::drivers cavemap::mapping util)
cavemap_target_defaults(cavemap_sim)

add_executable(cavemap
  src/api_client.cpp
  src/cmd_decode.cpp
  src/cmd_demo.cpp
  src/cmd_map.cpp
  src/cmd_status.cpp
  src/cmd_watch.cpp
  src/main.cpp
  # Slices and exports (issue 10).
  src/cmd_export.cpp
  src/cmd_slice.cpp
  src/map_source.cpp
  src/png_image.cpp
  src/progress.cpp
  src/slice_output.cpp
)
target_link_libraries(cavemap PRIVATE cavemap::sim CLI11::CLI11 PNG::PNG)
target_compile_definitions(cavemap PRIVATE
  CAVEMAP_VERSION="${PROJECT_VERSION}"
  CAVEMAP_SAMPLE_CONFIG_SOURCE="${PROJECT_SOURCE_DIR}/systemd/cavemapd.sample.json"
  CAVEMAP_SAMPLE_CONFIG_INSTALLED="${CMAKE_INSTALL_FULL_DOCDIR}/cavemapd.sample.json")
cavemap_target_defaults(cavemap)
install(TARGETS cavemap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
