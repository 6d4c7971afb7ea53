cavemap_add_gtest(test_protocol_common LABEL unit
  SOURCES test_bytes.cpp test_config_reader.cpp test_stream_decoder.cpp test_record_json.cpp
          test_log.cpp)
cavemap_add_gtest(test_drivers_unit LABEL unit
  SOURCES test_bus.cpp test_device_config.cpp)
cavemap_add_gtest(test_daemon_config LABEL unit
  SOURCES test_daemon_config.cpp test_watch_hub.cpp test_api_request.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_nmea LABEL unit
  SOURCES test_nmea_framer.cpp test_nmea_decoder.cpp test_gpsd_json.cpp)
cavemap_add_gtest(test_usb_discovery LABEL unit SOURCES test_usb_discovery.cpp LIBS cavemap::daemon)
cavemap_add_gtest(test_world LABEL unit TIMEOUT 120
  SOURCES test_world_geometry.cpp test_world_echo.cpp test_world_accuracy.cpp
          test_world_survey.cpp test_world_sonar.cpp)
