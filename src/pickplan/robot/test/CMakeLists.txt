file(GLOB ROBOT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_robot_tests SOURCES ${ROBOT_TEST_SOURCES} DEPS pickplan::robot)
