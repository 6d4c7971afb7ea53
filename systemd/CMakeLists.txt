# systemd/: the unit, sysusers entry, udev rules, the sample configuration, and the .deb's
# maintainer scripts (used by cmake/CavemapPackaging.cmake).
install(CODE "set(CAVEMAP_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
              set(CAVEMAP_UNIT_DIR \"${CAVEMAP_SYSTEMD_UNIT_DIR}\")")
install(SCRIPT install_system_files.cmake)
install(FILES cavemap.sysusers.conf DESTINATION ${CAVEMAP_SYSUSERS_DIR} RENAME cavemap.conf)
install(FILES 60-cavemap.rules DESTINATION ${CAVEMAP_UDEV_RULES_DIR})
install(FILES cavemapd.sample.json DESTINATION ${CMAKE_INSTALL_DOCDIR})
