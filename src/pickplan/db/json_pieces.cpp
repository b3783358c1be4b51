#include "pickplan/db/json_pieces.hpp"

#include <cmath>

#include "pickplan/geometry/rotation.hpp"

namespace pickplan::db {

using nlohmann::json;

json vec_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json xyz_json(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }

json pose_json(const Eigen::Isometry3d& p) {
  const Eigen::Quaterniond q = geometry::output_quaternion(p.linear());
  return {{"position", xyz_json(p.translation())},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json contacts_json(const std::vector<hand::HandContact>& contacts,
                   const std::vector<std::string>& links) {
  json a = json::array();
  for (const auto& c : contacts) {
    const bool known = c.link >= 0 && static_cast<std::size_t>(c.link) < links.size();
    a.push_back({{"point_m", vec_json(c.point)},
                 {"normal", vec_json(c.normal)},
                 {"link", known ? json(links[static_cast<std::size_t>(c.link)]) : json(nullptr)},
                 {"finger", c.finger},
                 {"model", c.soft ? "soft_finger" : "point"}});
  }
  return a;
}

json json_or_text(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return text;
  }
}

std::vector<std::string> link_names(const hand::HandModel& hand) {
  std::vector<std::string> names;
  for (const auto& l : hand.kinematics.links) names.push_back(l.name);
  return names;
}

}  // namespace pickplan::db
