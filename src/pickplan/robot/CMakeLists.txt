pickplan_module(robot
  SOURCES robot_model.cpp urdf_parser.cpp ik.cpp analytic_ik.cpp srdf.cpp trajectory.cpp check.cpp
  PUBLIC_DEPS pickplan::geometry Eigen3::Eigen
  PRIVATE_DEPS tinyxml2::tinyxml2 nlohmann_json::nlohmann_json)
