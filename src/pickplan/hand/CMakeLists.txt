pickplan_module(hand
  SOURCES hand_model.cpp closing.cpp articulated.cpp distance.cpp hull2d.cpp
  PUBLIC_DEPS pickplan::robot
  PRIVATE_DEPS yaml-cpp)
target_compile_definitions(pickplan_hand PRIVATE PICKPLAN_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
