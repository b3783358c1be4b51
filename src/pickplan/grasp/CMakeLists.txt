find_package(Threads REQUIRED)
pickplan_module(grasp
  SOURCES evaluate.cpp grasp.cpp robust.cpp
  PUBLIC_DEPS pickplan::hand pickplan::quality
  PRIVATE_DEPS Threads::Threads)
