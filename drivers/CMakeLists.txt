# cavemap::drivers — Asio lives here: transports, the device session, one folder per device family.
add_library(cavemap_drivers
  src/asio_impl.cpp
  src/bus.cpp
  src/device_config.cpp
  src/device_session.cpp
  src/driver_registry.cpp
  src/port_holders.cpp
  src/raw_driver.cpp
  src/serial_transport.cpp
  src/tcp_listen.cpp
  src/tcp_transport.cpp
  src/transport.cpp
  _template/template_driver.cpp
  gps/src/baud_hunter.cpp
  gps/src/gpsd_driver.cpp
  gps/src/hunting_nmea_listener.cpp
  gps/src/nmea_gps_driver.cpp
  tether/src/kcf_tether_driver.cpp
  usb/src/hotplug_monitor.cpp
  usb/src/usb_discovery.cpp
  sonar/src/seanet_config.cpp
  sonar/src/seanet_driver.cpp
  rov/src/videoray_pro3_driver.cpp
  rov/src/videoray_pro4_driver.cpp
  rov/src/videoray_cockpit_driver.cpp
)
add_library(cavemap::drivers ALIAS cavemap_drivers)
target_include_directories(cavemap_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/gps/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/tether/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/usb/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/sonar/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/rov/include>)
target_compile_definitions(cavemap_drivers PUBLIC
  BOOST_ASIO_SEPARATE_COMPILATION BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(cavemap_drivers PUBLIC cavemap::protocol Boost::headers Threads::Threads
  PRIVATE PkgConfig::LIBUSB)
cavemap_target_defaults(cavemap_drivers)
# Asio's own implementation is third-party code: compiled once, without our warning set.
set_source_files_properties(src/asio_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")
