pickplan_module(quality
  SOURCES contact.cpp epsilon.cpp qhull_reference.cpp
  PUBLIC_DEPS pickplan::core Eigen3::Eigen
  PRIVATE_DEPS Qhull::qhull_r)
