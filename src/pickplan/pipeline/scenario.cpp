#include "pickplan/pipeline/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/resting.hpp"
#include "pickplan/core/input_file.hpp"

namespace pickplan::pipeline {
namespace {

namespace fs = std::filesystem;

class Reader {
 public:
  explicit Reader(fs::path file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(file_.string() + ": " + where + ": " + what);
  }

  void keys(const YAML::Node& n, const std::string& where, const std::set<std::string>& known) const {
    if (!n.IsMap()) fail(where, "expected a mapping");
    for (const auto& kv : n) {
      const auto k = kv.first.as<std::string>();
      if (!known.count(k)) {
        std::string list;
        for (const auto& x : known) list += (list.empty() ? "" : ", ") + x;
        fail(where, "unknown key '" + k + "' (known: " + list + ")");
      }
    }
  }

  double number(const YAML::Node& n, const std::string& where) const {
    double x = 0;
    try {
      x = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(where, "expected a number");
    }
    if (!std::isfinite(x)) fail(where, "must be finite");
    return x;
  }

  std::string text(const YAML::Node& n, const std::string& where) const {
    if (!n.IsScalar()) fail(where, "expected a string");
    return n.as<std::string>();
  }

  fs::path path(const YAML::Node& n, const std::string& where) const {
    fs::path p = text(n, where);
    if (p.is_relative()) p = file_.parent_path() / p;
    if (!fs::is_regular_file(p)) fail(where, "no such file " + p.string());
    return p;
  }

  Vec3 vec3(const YAML::Node& n, const std::string& where) const {
    if (!n.IsSequence() || n.size() != 3) fail(where, "expected [x, y, z]");
    return Vec3(number(n[0], where), number(n[1], where), number(n[2], where));
  }

  /// {position: {x, y, z}, orientation: {x, y, z, w}}, either part optional.
  Pose pose(const YAML::Node& n, const std::string& where) const {
    keys(n, where, {"position", "orientation"});
    Pose p = Pose::Identity();
    if (const auto t = n["position"]) {
      keys(t, where + ".position", {"x", "y", "z"});
      for (int k = 0; k < 3; ++k) {
        const char* c = k == 0 ? "x" : (k == 1 ? "y" : "z");
        if (t[c]) p.translation()[k] = number(t[c], where + ".position." + c);
      }
    }
    if (const auto o = n["orientation"]) {
      keys(o, where + ".orientation", {"x", "y", "z", "w"});
      for (const char* c : {"x", "y", "z", "w"}) {
        if (!o[c]) fail(where + ".orientation", std::string("missing '") + c + "'");
      }
      const Eigen::Quaterniond q(number(o["w"], where), number(o["x"], where),
                                 number(o["y"], where), number(o["z"], where));
      if (std::abs(q.norm() - 1) > 1e-3) fail(where + ".orientation", "not a unit quaternion");
      p.linear() = q.normalized().toRotationMatrix();
    }
    return p;
  }

 private:
  fs::path file_;
};

}  // namespace

const ScenarioPart& Scenario::part(const std::string& n) const {
  std::string list;
  for (const auto& p : parts) {
    if (p.name == n) return p;
    list += (list.empty() ? "" : ", ") + p.name;
  }
  throw InputError(file.string() + ": no part named '" + n + "' (parts: " + list + ")");
}

Scenario Scenario::with_position(const std::string& n) const {
  std::string list;
  for (const auto& [name, pose] : positions) {
    if (name == n) {
      Scenario out = *this;
      out.base = pose;
      out.position = name;
      return out;
    }
    list += (list.empty() ? "" : ", ") + name;
  }
  throw InputError(file.string() + ": no robot position named '" + n + "' (positions: " +
                   (list.empty() ? "none" : list) + ")");
}

Scenario Scenario::with_hand(const std::string& n) const {
  std::string list;
  for (const auto& h : hands) {
    if (h == n || fs::path(h).stem() == n) {
      Scenario out = *this;
      out.hand = h;
      return out;
    }
    list += (list.empty() ? "" : ", ") + fs::path(h).stem().string();
  }
  throw InputError(file.string() + ": no hand named '" + n + "' (hands: " + list + ")");
}

namespace {

// The scenario's sections, each read into `s` (fixtures before parts: a part names the
// support it stands on).
void read_robot(const Reader& R, const YAML::Node& root, Scenario& s) {
  const auto robot = root["robot"];
  if (!robot) R.fail("top level", "missing 'robot'");
  R.keys(robot, "robot",
         {"urdf", "srdf", "group", "flange_link", "tcp_link", "base", "positions", "start"});
  for (const char* k : {"urdf", "flange_link", "tcp_link"}) {
    if (!robot[k]) R.fail("robot", std::string("missing '") + k + "'");
  }
  s.urdf = R.path(robot["urdf"], "robot.urdf");
  if (robot["srdf"]) s.srdf = R.path(robot["srdf"], "robot.srdf");
  if (robot["group"]) s.group = R.text(robot["group"], "robot.group");
  s.flange_link = R.text(robot["flange_link"], "robot.flange_link");
  s.tcp_link = R.text(robot["tcp_link"], "robot.tcp_link");
  if (robot["base"]) s.base = R.pose(robot["base"], "robot.base");
  if (const auto pos = robot["positions"]) {
    if (!pos.IsMap() || pos.size() == 0) R.fail("robot.positions", "expected {name: pose, ...}");
    for (const auto& kv : pos) {
      const auto n = kv.first.as<std::string>();
      s.positions.emplace_back(n, R.pose(kv.second, "robot.positions." + n));
    }
    s.base = s.positions.front().second;
    s.position = s.positions.front().first;
  }
  if (const auto st = robot["start"]) {
    if (!st.IsMap()) R.fail("robot.start", "expected {joint: value, ...}");
    for (const auto& kv : st) {
      const auto j = kv.first.as<std::string>();
      s.start[j] = R.number(kv.second, "robot.start." + j);
    }
  }
}

void read_hands(const Reader& R, const YAML::Node& root, Scenario& s) {
  auto hand_entry = [&](const YAML::Node& n, const std::string& where) {
    const std::string h = R.text(n, where);
    return h.find('/') != std::string::npos || h.ends_with(".yaml") ? R.path(n, where).string() : h;
  };
  if (root["hand"] && root["hands"]) R.fail("top level", "give 'hand' or 'hands', not both");
  if (root["hand"]) {
    s.hands.push_back(hand_entry(root["hand"], "hand"));
  } else if (const auto hs = root["hands"]) {
    if (!hs.IsSequence() || hs.size() == 0) R.fail("hands", "expected a list of hands");
    for (std::size_t i = 0; i < hs.size(); ++i) {
      s.hands.push_back(hand_entry(hs[i], "hands[" + std::to_string(i) + "]"));
    }
  } else {
    R.fail("top level", "missing 'hand'");
  }
  s.hand = s.hands.front();
}

void read_fixtures(const Reader& R, const YAML::Node& root, Scenario& s) {
  if (const auto fx = root["fixtures"]) {
    if (!fx.IsSequence()) R.fail("fixtures", "expected a list");
    for (std::size_t i = 0; i < fx.size(); ++i) {
      const std::string w = "fixtures[" + std::to_string(i) + "]";
      R.keys(fx[i], w, {"name", "size", "pose", "friction", "support"});
      sim::Fixture f;
      f.name = fx[i]["name"] ? R.text(fx[i]["name"], w + ".name") : "fixture" + std::to_string(i);
      if (!fx[i]["size"]) R.fail(w, "missing 'size'");
      f.size = R.vec3(fx[i]["size"], w + ".size");
      if ((f.size.array() <= 0).any()) R.fail(w + ".size", "every edge must be > 0");
      if (fx[i]["pose"]) f.pose = R.pose(fx[i]["pose"], w + ".pose");
      if (fx[i]["friction"]) f.friction = R.number(fx[i]["friction"], w + ".friction");
      if (fx[i]["support"]) f.support = fx[i]["support"].as<bool>();
      s.fixtures.push_back(f);
    }
  }
}

void read_parts(const Reader& R, const YAML::Node& root, Scenario& s) {
  const auto parts = root["parts"];
  if (!parts || !parts.IsSequence() || parts.size() == 0) R.fail("parts", "expected a list of parts");
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string w = "parts[" + std::to_string(i) + "]";
    R.keys(parts[i], w, {"name", "mesh", "unit", "size", "mass", "pose", "on", "rest"});
    ScenarioPart p;
    if (!parts[i]["mesh"]) R.fail(w, "missing 'mesh'");
    p.mesh = R.path(parts[i]["mesh"], w + ".mesh");
    p.name = parts[i]["name"] ? R.text(parts[i]["name"], w + ".name") : p.mesh.stem().string();
    if (parts[i]["unit"]) p.unit = R.text(parts[i]["unit"], w + ".unit");
    if (parts[i]["size"]) p.size = R.number(parts[i]["size"], w + ".size");
    if (p.size < 0) R.fail(w + ".size", "must be > 0 m (or omitted)");
    if (parts[i]["mass"]) p.mass = R.number(parts[i]["mass"], w + ".mass");
    if (!(p.mass > 0)) R.fail(w + ".mass", "must be > 0 kg");
    if (parts[i]["pose"]) p.pose = R.pose(parts[i]["pose"], w + ".pose");
    if (parts[i]["on"]) {
      p.on = R.text(parts[i]["on"], w + ".on");
      bool found = false;
      for (const auto& f : s.fixtures) found = found || (f.name == p.on && f.support);
      if (!found) R.fail(w + ".on", "no support fixture named '" + p.on + "'");
    }
    if (parts[i]["rest"]) {
      p.rest = R.text(parts[i]["rest"], w + ".rest");
      if (p.rest != "as_given" && p.rest != "stable") {
        R.fail(w + ".rest", "expected as_given or stable, got '" + p.rest + "'");
      }
      if (p.on.empty()) R.fail(w + ".rest", "needs 'on': a support to rest on");
    }
    s.parts.push_back(p);
  }
}

}  // namespace

Scenario load_scenario(const fs::path& yaml) {
  if (!fs::is_regular_file(yaml)) {
    throw InputError(yaml.string() + ": no such scenario file (a YAML file; see docs/pick.md)");
  }
  const std::string text = read_regular_file(yaml, "scenario YAML");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(yaml.string() + ": not valid YAML (" + e.what() + ")");
  }
  const Reader R(yaml);
  R.keys(root, "top level", {"name", "robot", "hand", "hands", "fixtures", "parts"});
  Scenario s;
  s.file = yaml;
  s.name = root["name"] ? R.text(root["name"], "name") : yaml.stem().string();
  read_robot(R, root, s);
  read_hands(R, root, s);
  read_fixtures(R, root, s);
  read_parts(R, root, s);
  return s;
}

double support_top(const Scenario& s, const ScenarioPart& part) {
  for (const auto& f : s.fixtures) {
    if (f.name == part.on) return (f.pose * Vec3(0, 0, 0.5 * f.size.z())).z();
  }
  return -std::numeric_limits<double>::infinity();
}

Pose resting_pose(const Scenario& s, const ScenarioPart& part, const geometry::TriangleMesh& mesh) {
  Pose p = part.pose;
  if (part.on.empty()) return p;
  if (part.rest == "stable") {
    const auto placements = geometry::stable_placements(mesh, geometry::compute_mass_properties(mesh).center_of_mass);
    if (placements.empty()) {
      throw InputError(s.file.string() + ": part '" + part.name +
                       "' has no stable face to rest on (rest: stable); give its orientation in "
                       "'pose' with rest: as_given");
    }
    p.linear() = part.pose.linear() * placements.front().rotation;
  }
  double low = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices()) low = std::min(low, (p.linear() * v).z());
  p.translation().z() = support_top(s, part) - low;
  return p;
}

}  // namespace pickplan::pipeline
