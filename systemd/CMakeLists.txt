# systemd/: the unit, udev rules and the sample configuration (installed as documentation).
install(FILES cavemapd.sample.json DESTINATION ${CMAKE_INSTALL_DOCDIR})
