#pragma once
// A grasp to draw from its record as `pickplan grasps plan --json` / `grasps show --json`
// print one (or a Python grasp dict turned into JSON): ε (top level or under "quality"),
// force closure, the closed hand's joints, contacts and the numbers the page lists.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pickplan/viewer/view_scene.hpp"

namespace pickplan::viewer {

/// The grasp with its TCP at `pose` (object frame) whose record is `record`: `q` is its
/// "final_q" when that has `dof` values, else `preshape_q`; index its "id" when it has one,
/// else `position`; numbers every scalar entry (of it and its "quality"). InputError naming
/// `where` for a malformed contact (needs "point_m": [x, y, z] and a non-zero "normal").
ViewGrasp grasp_from_record(const nlohmann::json& record, long position, const robot::Pose& pose,
                            const std::vector<double>& preshape_q, int dof,
                            const std::string& where);

}  // namespace pickplan::viewer
