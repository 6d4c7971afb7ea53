cavemap_add_gtest(test_serial_pty LABEL pty
  SOURCES test_serial_transport.cpp test_device_session.cpp test_pty_endpoint.cpp)
cavemap_add_gtest(test_videoray_pty LABEL pty SOURCES test_videoray_rov.cpp TIMEOUT 120)
