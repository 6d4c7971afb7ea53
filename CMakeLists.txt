cmake_minimum_required(VERSION 3.25)
project(cavemap VERSION 0.1.0 DESCRIPTION "3-D mapping of underwater caves with a scanning sonar"
  LANGUAGES CXX)

option(CAVEMAP_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(CAVEMAP_BUILD_BENCHMARKS "Build cavemap-bench (CI only runs it on a tiny input)" ON)
option(CAVEMAP_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(CAVEMAP_WERROR "Treat warnings as errors" ON)
option(CAVEMAP_UNITY_BUILD "Compile each cavemap target in batches of sources (docs/testing.md)" ON)
set(CAVEMAP_SANITIZE "" CACHE STRING "Sanitizers for every cavemap target: '' | address,undefined | thread")

if(CAVEMAP_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CAVEMAP_BUILD_FUZZERS needs clang (libFuzzer); configure with CXX=clang++")
endif()
if(CAVEMAP_SANITIZE MATCHES "thread" AND CAVEMAP_SANITIZE MATCHES "address")
  message(FATAL_ERROR "CAVEMAP_SANITIZE: thread and address sanitizers cannot be combined")
endif()

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every executable lands in one folder, so `cavemap demo` finds `cavemapd` beside itself.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
include(GNUInstallDirs)
include(cmake/CavemapTargetDefaults.cmake)

# Dependencies: Debian 12 packages only (setup.sh installs them).
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)                 # Asio (header-only)
find_package(spdlog 1.10 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(tl-expected 1.0 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(ZLIB REQUIRED)                       # CRC-32
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
find_package(GDAL 3.6 CONFIG REQUIRED)            # GeoTIFF, GeoJSON, KML exports (libgdal-dev)
include(cmake/CavemapInstallDirs.cmake)

add_subdirectory(protocol)
add_subdirectory(drivers)
add_subdirectory(mapping)
add_subdirectory(viewer)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(systemd)

install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
include(cmake/CavemapPackaging.cmake)

if(CAVEMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
