# cavemap::protocol — wire and file formats: no I/O, no Asio, no clocks.
add_library(cavemap_protocol
  src/api_request.cpp
  src/base64.cpp
  src/bytes.cpp
  src/config_reader.cpp
  src/log.cpp
  src/record_json.cpp
  src/stream_decoder.cpp
  src/wire_formats.cpp
)
add_library(cavemap::protocol ALIAS cavemap_protocol)
target_include_directories(cavemap_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_protocol
  PUBLIC tl::expected spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB)
cavemap_target_defaults(cavemap_protocol)
