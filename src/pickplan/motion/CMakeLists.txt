# OMPL (Debian libompl-dev): only libompl itself is linked; it brings its Boost libraries.
find_package(ompl REQUIRED)
find_library(PICKPLAN_OMPL_LIBRARY NAMES ompl PATHS /usr/lib/x86_64-linux-gnu REQUIRED)
pickplan_module(motion
  SOURCES planner.cpp ik_goals.cpp constraint.cpp rrt_connect.cpp simplify.cpp time_parameterize.cpp ompl_planner.cpp
          benchmark.cpp planning_robot.cpp ompl_log.cpp
  PUBLIC_DEPS pickplan::collision pickplan::robot pickplan::grasp
  PRIVATE_DEPS ${PICKPLAN_OMPL_LIBRARY})
# benchmark.cpp uses nlohmann-json (header-only, in /usr/include): its CMake target is not linked
# here, as its -isystem /usr/include would break the OMPL sources' include order.
# OMPL's headers (and Boost's) stay private to ompl_planner.cpp.
set_source_files_properties(ompl_planner.cpp PROPERTIES INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}")
target_compile_definitions(pickplan_motion PRIVATE PICKPLAN_MOTION_VERSION="${PROJECT_VERSION}")
