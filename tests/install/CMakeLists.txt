# What cavemap ships: install layout, the systemd unit (verify + exposure score), the .deb.
# The exposure bound is what the unit scores today (1.3, "OK") with a little room; raising it
# needs a reason in the commit.
add_test(NAME install.layout_unit_and_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${PROJECT_BINARY_DIR} 1.6)
set_tests_properties(install.layout_unit_and_package PROPERTIES LABELS install TIMEOUT 300
  RUN_SERIAL TRUE)
