file(GLOB COLLISION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_collision_tests SOURCES ${COLLISION_TEST_SOURCES}
  DEPS pickplan::collision tinyxml2::tinyxml2)
