file(GLOB QUALITY_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_quality_tests SOURCES ${QUALITY_TEST_SOURCES} DEPS pickplan::quality)
