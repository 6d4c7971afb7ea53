cavemap_add_gtest(test_daemon_e2e LABEL e2e SOURCES test_daemon.cpp test_systemd_notify.cpp)
add_dependencies(test_daemon_e2e cavemapd cavemap)
cavemap_add_gtest(test_cli_fill LABEL e2e SOURCES test_cli_fill.cpp LIBS cavemap_fill_worlds
  TIMEOUT 120)
add_dependencies(test_cli_fill cavemap cavemapd)
