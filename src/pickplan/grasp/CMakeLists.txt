find_package(Threads REQUIRED)
pickplan_module(grasp
  SOURCES evaluate.cpp generator.cpp generator_registry.cpp grasp.cpp medial.cpp medial_jaw.cpp medial_prediction.cpp
    medial_sites.cpp
    primitives.cpp robust.cpp sampling_generators.cpp
  PUBLIC_DEPS pickplan::hand pickplan::quality
  PRIVATE_DEPS Threads::Threads)
