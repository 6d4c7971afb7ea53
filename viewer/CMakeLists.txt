# cavemap::viewer — the live 3-D viewer: an HTTP and WebSocket server (Boost.Beast) for the page
# in web/, and a Foxglove WebSocket server; used by cavemapd and by `cavemap view` (docs/viewer.md).
add_library(cavemap_viewer
  src/beast_impl.cpp
  src/foxglove_messages.cpp
  src/foxglove_session.cpp
  src/http_server.cpp
  src/live_model.cpp
  src/page_frames.cpp
  src/page_session.cpp
  src/viewer_server.cpp
  src/web_files.cpp
)
add_library(cavemap::viewer ALIAS cavemap_viewer)
target_include_directories(cavemap_viewer PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_viewer PUBLIC cavemap::drivers cavemap::mapping)
# Beast is compiled once, in beast_impl.cpp (its implementation is third-party code: no warnings).
target_compile_definitions(cavemap_viewer PRIVATE BOOST_BEAST_SEPARATE_COMPILATION)
set_source_files_properties(src/beast_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")
cavemap_target_defaults(cavemap_viewer)

# The page's files: copied beside the binaries in the build tree (bin/../share/cavemap/web, as
# under the install prefix), so cavemapd and `cavemap view` find them in both.
set(cavemap_web_files web/index.html web/viewer.js web/viewer.css)
set(cavemap_web_outputs)
foreach(f IN LISTS cavemap_web_files)
  get_filename_component(name ${f} NAME)
  set(out ${PROJECT_BINARY_DIR}/share/cavemap/web/${name})
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${out}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND cavemap_web_outputs ${out})
endforeach()
add_custom_target(cavemap_web ALL DEPENDS ${cavemap_web_outputs})
add_dependencies(cavemap_viewer cavemap_web)
install(FILES ${cavemap_web_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/cavemap/web)
