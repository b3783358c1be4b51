file(GLOB GRASP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_grasp_tests SOURCES ${GRASP_TEST_SOURCES} DEPS pickplan::grasp)
