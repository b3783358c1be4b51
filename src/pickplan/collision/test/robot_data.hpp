#pragma once
// Test helpers: the Panda of ../shared/data and the disabled pairs of its SRDF (read here
// with a few lines of tinyxml2; the robot module owns real SRDF support).
#include <tinyxml2.h>

#include <string>
#include <utility>
#include <vector>

#include "pickplan/collision/scene.hpp"
#include "test_support.hpp"

namespace pickplan::collision::testing {

inline std::vector<std::pair<std::string, std::string>> srdf_disabled_pairs(
    const std::filesystem::path& srdf) {
  std::vector<std::pair<std::string, std::string>> out;
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(srdf.c_str()) != tinyxml2::XML_SUCCESS) return out;
  const auto* root = doc.RootElement();
  for (const auto* e = root ? root->FirstChildElement("disable_collisions") : nullptr; e;
       e = e->NextSiblingElement("disable_collisions"))
    out.emplace_back(e->Attribute("link1"), e->Attribute("link2"));
  return out;
}

inline std::filesystem::path panda_dir() {
  return ::pickplan::testing::shared_data() / "robots/panda";
}

inline AllowedCollisionMatrix panda_acm(const robot::RobotModel& m) {
  return AllowedCollisionMatrix::from_names(m, srdf_disabled_pairs(panda_dir() / "panda.srdf"));
}

}  // namespace pickplan::collision::testing
