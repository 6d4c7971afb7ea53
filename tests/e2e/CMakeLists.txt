cavemap_add_gtest(test_daemon_e2e LABEL e2e SOURCES test_daemon.cpp test_systemd_notify.cpp)
add_dependencies(test_daemon_e2e cavemapd cavemap)
cavemap_add_gtest(test_gps_e2e LABEL e2e SOURCES test_gps_e2e.cpp TIMEOUT 60)
add_dependencies(test_gps_e2e cavemapd)
