# Runs at install time (install(SCRIPT)), so it sees the prefix actually installed to: the unit
# names the real path of cavemapd, and the configuration goes to /etc for a /usr install (the
# Debian package) and under the prefix otherwise. Inputs: CAVEMAP_SOURCE_DIR, CAVEMAP_UNIT_DIR.
set(prefix "${CMAKE_INSTALL_PREFIX}")
set(CAVEMAP_SBINDIR "${prefix}/sbin")
set(CAVEMAP_DOCDIR "${prefix}/share/doc/cavemap")
if(prefix STREQUAL "/usr")
  set(etc "/etc")
else()
  set(etc "${prefix}/etc")
endif()
set(CAVEMAP_CONFIG "${etc}/cavemap/cavemapd.json")

set(unit "$ENV{DESTDIR}${prefix}/${CAVEMAP_UNIT_DIR}/cavemapd.service")
message(STATUS "Installing: ${unit}")
configure_file("${CAVEMAP_SOURCE_DIR}/systemd/cavemapd.service.in" "${unit}" @ONLY)

set(config "$ENV{DESTDIR}${CAVEMAP_CONFIG}")
if(EXISTS "${config}")
  # Never overwrite a site's configuration: it holds its serial numbers and calibration.
  message(STATUS "Keeping: ${config}")
else()
  message(STATUS "Installing: ${config}")
  # Owner and the service's group only: it may hold the API token (postinst sets the group).
  file(COPY "${CAVEMAP_SOURCE_DIR}/systemd/cavemapd.sample.json" DESTINATION "$ENV{DESTDIR}${etc}/cavemap"
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ)
  file(RENAME "$ENV{DESTDIR}${etc}/cavemap/cavemapd.sample.json" "${config}")
endif()
