pickplan_module(grasp
  SOURCES evaluate.cpp generator.cpp grasp.cpp medial.cpp sampling_generators.cpp
  PUBLIC_DEPS pickplan::hand pickplan::quality)
