# One libFuzzer target per framer and decoder (cavemap_add_fuzzer, tests/CMakeLists.txt).
cavemap_add_fuzzer(fuzz_daemon_config SOURCES fuzz_daemon_config.cpp LIBS cavemap::daemon)
cavemap_add_fuzzer(fuzz_api_request SOURCES fuzz_api_request.cpp LIBS cavemap::protocol)
cavemap_add_fuzzer(fuzz_map_file SOURCES fuzz_map_file.cpp LIBS cavemap::mapping ZLIB::ZLIB)
cavemap_add_fuzzer(fuzz_fill_params SOURCES fuzz_fill_params.cpp LIBS cavemap::mapping)
