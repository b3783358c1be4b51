# Integration tests: the CLI end to end, and the shared real-data suite.
file(GLOB INTEGRATION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_integration_tests SOURCES ${INTEGRATION_TEST_SOURCES} DEPS pickplan::geometry pickplan::db pickplan::viewer ZLIB::ZLIB
  SQLite::SQLite3)
add_dependencies(pickplan_integration_tests pickplan)
target_compile_definitions(pickplan_integration_tests PRIVATE PICKPLAN_CLI="$<TARGET_FILE:pickplan>"
  PICKPLAN_BUILD_DIR="${CMAKE_BINARY_DIR}")

# Services the tests start themselves (release builds only: under the sanitizers the daemons'
# time limits, not pickplan, would be what is tested). Exit 77 = skipped (not installed); under
# CI=true the script fails instead.
if(NOT PICKPLAN_SANITIZE)
  add_test(NAME Slurm.ArrayJobOfFourShardsMergedEqualsOneProcess
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_array_test.sh $<TARGET_FILE:pickplan>
      ${PROJECT_SOURCE_DIR})
  set_tests_properties(Slurm.ArrayJobOfFourShardsMergedEqualsOneProcess PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
