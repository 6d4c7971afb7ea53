# One libFuzzer target per framer and decoder (cavemap_add_fuzzer, tests/CMakeLists.txt).
cavemap_add_fuzzer(fuzz_daemon_config SOURCES fuzz_daemon_config.cpp LIBS cavemap::daemon)
cavemap_add_fuzzer(fuzz_api_request SOURCES fuzz_api_request.cpp LIBS cavemap::protocol)
cavemap_add_fuzzer(fuzz_nmea SOURCES fuzz_nmea.cpp LIBS cavemap::protocol)
cavemap_add_fuzzer(fuzz_gpsd_json SOURCES fuzz_gpsd_json.cpp LIBS cavemap::protocol)
