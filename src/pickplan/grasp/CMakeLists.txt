pickplan_module(grasp
  SOURCES evaluate.cpp
  PUBLIC_DEPS pickplan::hand pickplan::quality)
