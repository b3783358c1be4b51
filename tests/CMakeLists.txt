# Integration tests: the CLI end to end, and the shared real-data suite.
file(GLOB INTEGRATION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_integration_tests SOURCES ${INTEGRATION_TEST_SOURCES} DEPS pickplan::geometry pickplan::db pickplan::viewer ZLIB::ZLIB
  SQLite::SQLite3)
add_dependencies(pickplan_integration_tests pickplan)
target_compile_definitions(pickplan_integration_tests PRIVATE PICKPLAN_CLI="$<TARGET_FILE:pickplan>"
  PICKPLAN_BUILD_DIR="${CMAKE_BINARY_DIR}")
