#include "pickplan/motion/planning_robot.hpp"

#include <algorithm>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"

namespace pickplan::motion {

PlanningRobot load_planning_robot(const std::filesystem::path& urdf,
                                  const std::filesystem::path& srdf) {
  const Stopwatch watch;
  PlanningRobot r;
  r.model = robot::load_urdf(urdf);
  if (!srdf.empty()) {
    r.srdf = robot::load_srdf(srdf, &r.model);
    std::vector<std::pair<std::string, std::string>> pairs;
    for (const auto& d : r.srdf->disabled_collisions) pairs.emplace_back(d.link1, d.link2);
    r.acm = collision::AllowedCollisionMatrix::from_names(r.model, pairs);
  }
  r.links = collision::make_robot_bodies(r.model, r.acm);
  r.load_s = watch.seconds();
  const Stopwatch gen;
  r.spheres = collision::generate_sphere_model(r.model, r.links);
  r.spheres_s = gen.seconds();
  return r;
}

std::vector<int> group_active_joints(const PlanningRobot& r, std::string_view group) {
  std::vector<int> q;
  if (group.empty()) return q;
  if (!r.srdf)
    throw InputError("planning group '" + std::string(group) +
                     "' needs the robot's SRDF (give --srdf FILE)");
  for (int j : robot::group_joints(*r.srdf, r.model, group))
    if (r.model.joints[j].q_index >= 0) q.push_back(r.model.joints[j].q_index);
  std::sort(q.begin(), q.end());
  if (q.empty())
    throw InputError("planning group '" + std::string(group) + "' has no moving joint");
  return q;
}

}  // namespace pickplan::motion
