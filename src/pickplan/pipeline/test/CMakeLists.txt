find_package(mujoco REQUIRED)  # the test compiles an exported model with MuJoCo itself
file(GLOB PIPELINE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
pickplan_test(pickplan_pipeline_tests
  SOURCES ${PIPELINE_TEST_SOURCES}
  DEPS pickplan::pipeline mujoco::mujoco)
