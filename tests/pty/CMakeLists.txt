cavemap_add_gtest(test_serial_pty LABEL pty
  SOURCES test_serial_transport.cpp test_device_session.cpp test_pty_endpoint.cpp)
cavemap_add_gtest(test_gps_tether_pty LABEL pty SOURCES test_gps_tether.cpp TIMEOUT 120)
cavemap_add_gtest(test_gpsd_source LABEL pty SOURCES test_gpsd_source.cpp TIMEOUT 120)
cavemap_add_gtest(test_usb_link LABEL pty SOURCES test_usb_link.cpp TIMEOUT 60)
