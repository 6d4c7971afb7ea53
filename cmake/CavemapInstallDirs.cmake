# Where the system files go, relative to the install prefix, so that one build can be installed
# under /usr/local, into a staging directory, or packaged for /usr (`cpack -D
# CPACK_PACKAGING_INSTALL_PREFIX=/usr`) without reconfiguring. With the /usr prefix these are
# the Debian 12 locations (merged /usr: /usr/lib/systemd/system is /lib/systemd/system).
set(CAVEMAP_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "unit directory, relative to the prefix")
set(CAVEMAP_SYSUSERS_DIR "lib/sysusers.d" CACHE STRING "sysusers.d directory, relative to the prefix")
set(CAVEMAP_UDEV_RULES_DIR "lib/udev/rules.d" CACHE STRING "udev rules directory, relative to the prefix")
