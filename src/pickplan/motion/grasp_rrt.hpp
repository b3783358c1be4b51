#pragma once
// Grasp-RRT's target: an object to pick with a hand the robot carries. The planner
// ("grasp-rrt", make_planner) grows RRT-Connect's start tree and, while it grows, proposes
// grasp hypotheses from the tree's configurations nearest the object: the hand's TCP at such
// a configuration looks at the object, an approach toward it (randomised within a cone) meets
// the surface, the closing axis follows the TCP's (turned at random at times), and the one
// candidate evaluation of the grasp module (grasp::CandidateEvaluator: placing, closing,
// force closure, ε) decides. A kept grasp becomes a pose goal: its IK solutions root the goal
// tree, which the start tree then tries to reach. The result names the grasp and its motion.
#include "pickplan/grasp/generator.hpp"
#include "pickplan/motion/planner.hpp"

namespace pickplan::motion {

struct GraspTarget {
  const grasp::ObjectContext* object = nullptr;  ///< the object in its own frame
  const hand::HandModel* hand = nullptr;
  robot::Pose object_pose = robot::Pose::Identity();  ///< in the robot's root frame
  int tcp_link = -1;                                  ///< the robot link carrying the TCP
  robot::Pose tcp_offset = robot::Pose::Identity();   ///< the hand's TCP in that link
  /// Placement and scoring of the hypotheses (as grasps plan's: hand_blocked keeps the hand
  /// off a support, preshape, placement, eval).
  grasp::PlanSettings settings;
  double min_epsilon = 0;  ///< force-closure grasps with a lower ε are not goals
  double cone_deg = 25;    ///< approach directions within this angle of the look at the object
};

}  // namespace pickplan::motion
