#pragma once
// The planner implementations make_planner hands out.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/motion/planner.hpp"

namespace pickplan::motion::detail {

std::unique_ptr<MotionPlanner> make_rrt_connect();
/// IK-RRT (Vahrenkamp et al.): RRT-Connect drawing goal-tree roots from IK of the pose goals.
std::unique_ptr<MotionPlanner> make_ik_rrt();
/// Grasp-RRT: RRT-Connect proposing grasp hypotheses while it grows (motion/grasp_rrt.hpp).
std::unique_ptr<MotionPlanner> make_grasp_rrt();
/// OMPL's geometric planner `name` (RRTConnect, RRTstar, ...) on the same checkers; throws
/// InputError for a name OMPL's adapter does not know.
std::unique_ptr<MotionPlanner> make_ompl_planner(std::string_view name);
std::vector<std::string> ompl_planner_names();

}  // namespace pickplan::motion::detail
