find_package(fcl 0.7 REQUIRED)
pickplan_module(collision
  SOURCES scene.cpp mbm.cpp checker.cpp fcl_checker.cpp
  PUBLIC_DEPS pickplan::robot pickplan::geometry Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp fcl)
