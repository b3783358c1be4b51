file(GLOB DB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_db_tests SOURCES ${DB_TEST_SOURCES}
  DEPS pickplan::db SQLite::SQLite3 nlohmann_json::nlohmann_json)
