file(GLOB VIEWER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_viewer_tests SOURCES ${VIEWER_TEST_SOURCES} DEPS pickplan::viewer)
