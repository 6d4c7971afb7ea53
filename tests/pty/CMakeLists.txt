cavemap_add_gtest(test_serial_pty LABEL pty
  SOURCES test_serial_transport.cpp test_device_session.cpp test_pty_endpoint.cpp)
cavemap_add_gtest(test_acqlog_pty LABEL "pty;tsan" TIMEOUT 120
  SOURCES test_acquisition_log.cpp LIBS cavemap::daemon cavemap_mcap_check)
cavemap_add_gtest(test_gps_tether_pty LABEL pty SOURCES test_gps_tether.cpp TIMEOUT 120)
cavemap_add_gtest(test_gpsd_source LABEL pty SOURCES test_gpsd_source.cpp TIMEOUT 120)
cavemap_add_gtest(test_usb_link LABEL pty SOURCES test_usb_link.cpp TIMEOUT 60)
cavemap_add_gtest(test_sonar_pty LABEL pty SOURCES test_sonar_driver.cpp TIMEOUT 180)
cavemap_add_gtest(test_videoray_pty LABEL pty SOURCES test_videoray_rov.cpp TIMEOUT 120)
cavemap_add_gtest(test_videoray_cockpit_pty LABEL pty SOURCES test_videoray_cockpit.cpp TIMEOUT 120)
