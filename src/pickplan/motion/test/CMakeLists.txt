file(GLOB MOTION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_motion_tests SOURCES ${MOTION_TEST_SOURCES}
  DEPS pickplan::motion tinyxml2::tinyxml2)
