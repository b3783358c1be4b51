#include "pickplan/viewer/grasp_record.hpp"

#include <limits>

#include "pickplan/core/error.hpp"

namespace pickplan::viewer {

using nlohmann::json;

namespace {

double optional_number(const json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>()
                                               : std::numeric_limits<double>::quiet_NaN();
}

hand::HandContact contact_from(const json& c) {
  hand::HandContact h;
  const auto p = c.at("point_m").get<std::vector<double>>();
  const auto n = c.at("normal").get<std::vector<double>>();
  if (p.size() != 3 || n.size() != 3) throw std::invalid_argument("size");
  h.point = Eigen::Vector3d(p[0], p[1], p[2]);
  h.normal = Eigen::Vector3d(n[0], n[1], n[2]);
  if (!h.point.allFinite() || !h.normal.allFinite() || !(h.normal.norm() > 0))
    throw std::invalid_argument("value");
  h.normal.normalize();
  h.finger = c.contains("finger") && c["finger"].is_number_integer() ? c["finger"].get<int>() : -1;
  return h;
}

}  // namespace

ViewGrasp grasp_from_record(const json& r, long position, const robot::Pose& pose,
                            const std::vector<double>& preshape_q, int dof,
                            const std::string& where) {
  const json& quality = r.contains("quality") && r["quality"].is_object() ? r["quality"] : r;
  ViewGrasp g;
  g.index = r.contains("id") && r["id"].is_number_integer() ? r["id"].get<long>() : position;
  g.pose = pose;
  g.q = preshape_q;
  if (r.contains("final_q") && r["final_q"].is_array() &&
      static_cast<int>(r["final_q"].size()) == dof) {
    try {
      g.q = r["final_q"].get<std::vector<double>>();
    } catch (const json::exception&) {
      throw InputError(where + ": final_q must be an array of numbers");
    }
  }
  g.epsilon = optional_number(quality, "epsilon");
  g.force_closure = quality.contains("force_closure") && quality["force_closure"].is_boolean() &&
                    quality["force_closure"].get<bool>();
  if (r.contains("contacts") && r["contacts"].is_array()) {
    for (const auto& c : r["contacts"]) {
      try {
        g.contacts.push_back(contact_from(c));
      } catch (const std::exception&) {
        throw InputError(where + ": contact " + std::to_string(g.contacts.size()) +
                         " needs \"point_m\": [x, y, z] and a non-zero \"normal\": [x, y, z]");
      }
    }
  }
  for (const auto* part : {&r, &quality})
    for (const auto& [k, v] : part->items())
      if (v.is_primitive() && k != "epsilon" && k != "force_closure") g.numbers[k] = v;
  return g;
}

}  // namespace pickplan::viewer
