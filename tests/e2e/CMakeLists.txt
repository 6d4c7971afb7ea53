cavemap_add_gtest(test_daemon_e2e LABEL e2e SOURCES test_daemon.cpp test_systemd_notify.cpp)
add_dependencies(test_daemon_e2e cavemapd cavemap)
cavemap_add_gtest(test_acqlog_e2e LABEL e2e TIMEOUT 300
  SOURCES test_acquisition_log_e2e.cpp LIBS cavemap_mcap_check)
add_dependencies(test_acqlog_e2e cavemapd cavemap)
cavemap_add_gtest(test_gps_e2e LABEL e2e SOURCES test_gps_e2e.cpp TIMEOUT 60)
add_dependencies(test_gps_e2e cavemapd)
cavemap_add_gtest(test_pose_e2e LABEL e2e SOURCES test_pose_e2e.cpp)
# The NMEA output read by gpsd and gpspipe (docs/georeferencing.md).
cavemap_add_gtest(test_nmea_e2e LABEL e2e SOURCES test_nmea_e2e.cpp TIMEOUT 90)
add_dependencies(test_nmea_e2e cavemapd)
# The GIS exports read back by GDAL/OGR and CloudCompare (docs/georeferencing.md).
cavemap_add_gtest(test_georef_export LABEL e2e SOURCES test_georef_export.cpp TIMEOUT 120
  LIBS PkgConfig::GEOGRAPHICLIB)
add_dependencies(test_georef_export cavemap)
add_dependencies(test_pose_e2e cavemapd)
# The daemon's pose against the simulator's true track (two pool stations at 8x, about 20 s).
# Its bounds for moving phases allow for scheduling delays; like the survey, it takes both of
# CI's cores so that ctest runs nothing beside it.
cavemap_add_gtest(test_pose_track_e2e LABEL e2e SOURCES test_pose_track_e2e.cpp TIMEOUT 180
  WHOLE)
add_dependencies(test_pose_track_e2e cavemapd)
set_tests_properties(test_pose_track_e2e PROPERTIES PROCESSORS 2)
# The localisation filter live in the daemon, on the first two stations of the pool survey.
cavemap_add_gtest(test_localise_live_e2e LABEL e2e SOURCES test_localise_live_e2e.cpp
  TIMEOUT 180 WHOLE LIBS cavemap_mcap_check)
add_dependencies(test_localise_live_e2e cavemapd cavemap)
set_tests_properties(test_localise_live_e2e PROPERTIES PROCESSORS 2)
cavemap_add_gtest(test_videoray_e2e LABEL e2e SOURCES test_videoray_daemon.cpp TIMEOUT 120)
add_dependencies(test_videoray_e2e cavemapd)
cavemap_add_gtest(test_import_v4log LABEL e2e TIMEOUT 120
  SOURCES test_import_v4log.cpp LIBS cavemap_mcap_check)
add_dependencies(test_import_v4log cavemap)
cavemap_add_gtest(test_cli_fill LABEL e2e SOURCES test_cli_fill.cpp LIBS cavemap_fill_worlds
  TIMEOUT 120)
add_dependencies(test_cli_fill cavemap cavemapd)
# The short pool survey through cavemapd (cavemap demo), its accuracy and its reproducibility.
# WHOLE: its three cases share one survey run; one process runs it once, not three times.
cavemap_add_gtest(test_survey_e2e LABEL e2e SOURCES test_survey_e2e.cpp TIMEOUT 420 WHOLE
  LIBS PkgConfig::GEOGRAPHICLIB)
add_dependencies(test_survey_e2e cavemapd cavemap)
# Its simulated head renders pings on a thread of its own and drops what it cannot render in
# time, so the map it measures depends on the CPU it gets: it takes both of CI's cores, and
# ctest starts nothing else beside it (docs/testing.md).
set_tests_properties(test_survey_e2e PROPERTIES PROCESSORS 2)
# A hostile local user: unbounded requests, shutdown during them, every connection slot held,
# broken configuration files, two devices on one port, two daemons on one set of devices.
cavemap_add_gtest(test_daemon_limits_e2e LABEL e2e SOURCES test_daemon_limits.cpp
  LIBS cavemap_mcap_check cavemap::mapping)
add_dependencies(test_daemon_limits_e2e cavemapd cavemap)
# The live viewer: headless Chromium on the page, a Foxglove client, hostile HTTP input, the
# log's Foxglove channels; one survey shared by the cases (WHOLE).
cavemap_add_gtest(test_viewer_e2e LABEL e2e SOURCES test_viewer_e2e.cpp LIBS cavemap_mcap_check
  TIMEOUT 240 WHOLE)
add_dependencies(test_viewer_e2e cavemapd cavemap)
