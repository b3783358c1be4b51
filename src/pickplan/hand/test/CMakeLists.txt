file(GLOB HAND_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_hand_tests SOURCES ${HAND_TEST_SOURCES} DEPS pickplan::hand)
