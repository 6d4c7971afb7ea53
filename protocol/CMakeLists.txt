# cavemap::protocol — wire and file formats: no I/O, no Asio, no clocks.
add_library(cavemap_protocol
  src/acqlog/channel_layout.cpp
  src/acqlog/mcap_format.cpp
  src/acqlog/mcap_reader.cpp
  src/acqlog/mcap_recover.cpp
  src/acqlog/mcap_writer.cpp
  src/acqlog/record_schemas.cpp
  src/api_request.cpp
  src/base64.cpp
  src/bytes.cpp
  src/config_reader.cpp
  src/log.cpp
  src/nmea/decode_cockpit.cpp
  src/nmea/decode_gnss.cpp
  src/nmea/decoder.cpp
  src/nmea/encoder.cpp
  src/nmea/framer.cpp
  src/nmea/gpsd_json.cpp
  src/nmea/position_report.cpp
  src/nmea/sentence.cpp
  src/nmea/stream.cpp
  src/record_json.cpp
  src/seanet/commands.cpp
  src/seanet/decoder.cpp
  src/seanet/framer.cpp
  src/seanet/head_params.cpp
  src/seanet/options.cpp
  src/seanet/packet.cpp
  src/seanet/replies.cpp
  src/seanet/v4log.cpp
  src/seanet/wire_format.cpp
  src/stream_decoder.cpp
  src/wire_formats.cpp
  src/videoray/options.cpp
  src/videoray/pro3_codec.cpp
  src/videoray/pro3_decoder.cpp
  src/videoray/pro3_framer.cpp
  src/videoray/pro4_codec.cpp
  src/videoray/pro4_decoder.cpp
  src/videoray/pro4_framer.cpp
  src/videoray/scanning_framer.cpp
  src/videoray/wire_formats.cpp
)
add_library(cavemap::protocol ALIAS cavemap_protocol)
target_include_directories(cavemap_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cavemap_protocol
  PUBLIC tl::expected spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB)
cavemap_target_defaults(cavemap_protocol)
