#pragma once
// The JSON pieces the grasp exports and the CLI write the same way: vectors, poses (ROS field
// names, quaternion w >= 0), contacts (the link by name), values not computed as null.
// Includes nlohmann/json: for JSON writers only (export.hpp does not include it).
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pickplan/hand/closing.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::db {

/// [x, y, z]
nlohmann::json vec_json(const Eigen::Vector3d& v);
/// {"x", "y", "z"}
nlohmann::json xyz_json(const Eigen::Vector3d& v);
/// {"position": {x, y, z}, "orientation": {x, y, z, w}} with w >= 0.
nlohmann::json pose_json(const Eigen::Isometry3d& p);
/// The number, or null when it is NaN/Inf (not computed).
nlohmann::json number_or_null(double x);
/// [{point_m, normal, link, finger, model}]: `link` is link_names[c.link], null when the
/// index is outside link_names (the hand's links are unknown).
nlohmann::json contacts_json(const std::vector<hand::HandContact>& contacts,
                             const std::vector<std::string>& link_names);
/// `text` parsed as JSON, or the text itself when it is not JSON (stored settings).
nlohmann::json json_or_text(const std::string& text);
/// The link names of a hand model, by link index.
std::vector<std::string> link_names(const hand::HandModel& hand);

}  // namespace pickplan::db
