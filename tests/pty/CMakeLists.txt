cavemap_add_gtest(test_serial_pty LABEL pty
  SOURCES test_serial_transport.cpp test_device_session.cpp test_pty_endpoint.cpp)
cavemap_add_gtest(test_sonar_pty LABEL pty SOURCES test_sonar_driver.cpp TIMEOUT 180)
