# Golden tests: every data/<driver>/<case>.raw is decoded with `cavemap decode --format <driver>`
# and compared with <case>.expected.jsonl (the decoder's own output, reviewed) and/or
# <case>.spec.jsonl (written by hand from the specification, checked by golden_spec_check; see
# README.md). New cases need no CMake change.
add_executable(golden_spec_check golden_spec_check.cpp)
target_link_libraries(golden_spec_check PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog)
cavemap_target_defaults(golden_spec_check)

file(GLOB golden_drivers LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/*)
foreach(dir ${golden_drivers})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(driver ${dir} NAME)
  file(GLOB cases CONFIGURE_DEPENDS ${dir}/*.raw)
  foreach(raw ${cases})
    get_filename_component(case ${raw} NAME_WE)
    add_test(NAME golden.${driver}.${case}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_golden.sh $<TARGET_FILE:cavemap> ${driver} ${raw}
              $<TARGET_FILE:golden_spec_check>)
    set_tests_properties(golden.${driver}.${case} PROPERTIES LABELS golden TIMEOUT 120)
  endforeach()
endforeach()
