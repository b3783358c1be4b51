file(GLOB CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_core_tests SOURCES ${CORE_TEST_SOURCES} DEPS pickplan::core)
