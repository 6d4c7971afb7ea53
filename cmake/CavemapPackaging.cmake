# CPack: `cpack -G DEB` in the build directory makes cavemap_<version>_<arch>.deb. Build with
# -DCMAKE_INSTALL_PREFIX=/usr so the files land where Debian expects them.
set(CPACK_PACKAGE_NAME cavemap)
set(CPACK_PACKAGE_VENDOR "cavemap")
set(CPACK_PACKAGE_CONTACT "cavemap maintainers <cavemap@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)   # dpkg-shlibdeps fills Depends: from the binaries
# libjs-three: three.js for the viewer page (read at run time from /usr/share/javascript/three).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser | systemd, libjs-three")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "udev")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
  "Acquisition daemon and tools that turn a small ROV with a Tritech scanning sonar into a\n\
 live 3-D mapper of underwater caves, cisterns and tunnels.")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/systemd/debian/postinst
  ${PROJECT_SOURCE_DIR}/systemd/debian/prerm
  ${PROJECT_SOURCE_DIR}/systemd/debian/postrm
  ${PROJECT_SOURCE_DIR}/systemd/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Only the runtime: tests and benchmarks are not installed.
include(CPack)
