pickplan_module(grasp
  SOURCES evaluate.cpp grasp.cpp
  PUBLIC_DEPS pickplan::hand pickplan::quality)
