// URDF reader on tinyxml2: every error names the file, the line and the element.
#include <tinyxml2.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "pickplan/core/input_file.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::robot {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

class Parser {
 public:
  Parser(std::string_view name, fs::path base, const UrdfLoadSettings& s)
      : name_(name), base_(std::move(base)), settings_(s) {}

  RobotModel parse(std::string_view xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
      throw InputError(name_ + ":" + std::to_string(doc.ErrorLineNum()) +
                       ": malformed XML: " + (doc.ErrorStr() ? doc.ErrorStr() : "?"));
    }
    const XMLElement* robot = doc.FirstChildElement("robot");
    if (robot == nullptr) throw InputError(name_ + ": no <robot> element: not a URDF file");
    RobotModel m;
    m.name = attr(robot, "name", "robot");
    std::unordered_map<std::string, int> link_index;
    parse_links(robot, m, link_index);
    std::vector<RawJoint> raw;
    std::unordered_map<std::string, int> joint_index;
    for (const XMLElement* e = robot->FirstChildElement("joint"); e;
         e = e->NextSiblingElement("joint")) {
      RawJoint r = parse_joint(e, link_index, joint_index);
      joint_index[r.j.name] = static_cast<int>(raw.size());
      raw.push_back(std::move(r));
    }
    m.root_link = single_root(m, raw);
    const std::vector<int> order = topological_order(m, raw);
    add_joints(m, raw, order, joint_index);
    check_mimic_chains(m, raw, order);
    for (std::size_t k = 0; k < m.joints.size(); ++k) {
      Joint& j = m.joints[k];
      if (j.type != JointType::kFixed && !j.mimic) {
        j.q_index = m.dof();
        m.q_joints.push_back(static_cast<int>(k));
      }
    }
    return m;
  }

 private:
  // A joint as read, before the joints are put in tree order: the name of the joint it
  // mimics and its element (for messages).
  struct RawJoint {
    Joint j;
    std::string mimic_of;
    const XMLElement* elem;
  };

  void parse_links(const XMLElement* robot, RobotModel& m,
                   std::unordered_map<std::string, int>& link_index) const {
    for (const XMLElement* e = robot->FirstChildElement("link"); e;
         e = e->NextSiblingElement("link")) {
      Link l;
      l.name = attr(e, "name", "link");
      if (link_index.count(l.name)) fail(e, "duplicate link '" + l.name + "'");
      for (const XMLElement* c = e->FirstChildElement("collision"); c;
           c = c->NextSiblingElement("collision")) {
        l.collision.push_back(geometry(c, l.name));
      }
      l.has_visual = e->FirstChildElement("visual") != nullptr;
      link_index[l.name] = static_cast<int>(m.links.size());
      m.links.push_back(std::move(l));
    }
    if (m.links.empty()) throw InputError(name_ + ": the robot has no <link>");
  }

  JointType joint_type(const XMLElement* e, const std::string& joint,
                       const std::string& type) const {
    if (type == "fixed") return JointType::kFixed;
    if (type == "revolute") return JointType::kRevolute;
    if (type == "continuous") return JointType::kContinuous;
    if (type == "prismatic") return JointType::kPrismatic;
    fail(e, "joint '" + joint + "' has type '" + type +
                "'; pickplan supports fixed, revolute, continuous and prismatic");
  }

  // One <joint> (its links by name in link_index; joint_index: the joints before it).
  RawJoint parse_joint(const XMLElement* e, const std::unordered_map<std::string, int>& link_index,
                       const std::unordered_map<std::string, int>& joint_index) const {
    RawJoint r{{}, {}, e};
    Joint& j = r.j;
    j.name = attr(e, "name", "joint");
    if (joint_index.count(j.name)) fail(e, "duplicate joint '" + j.name + "'");
    const std::string type = attr(e, "type", "joint '" + j.name + "'");
    j.type = joint_type(e, j.name, type);
    auto link_of = [&](const char* tag) {
      const XMLElement* x = e->FirstChildElement(tag);
      if (x == nullptr) fail(e, "joint '" + j.name + "' has no <" + tag + ">");
      const std::string ln = attr(x, "link", std::string("<") + tag + ">");
      auto it = link_index.find(ln);
      if (it == link_index.end()) {
        fail(x, "joint '" + j.name + "' names " + tag + " link '" + ln + "', which does not exist");
      }
      return it->second;
    };
    j.parent_link = link_of("parent");
    j.child_link = link_of("child");
    if (j.parent_link == j.child_link) fail(e, "joint '" + j.name + "' joins a link to itself");
    j.origin = origin(e->FirstChildElement("origin"), "joint '" + j.name + "'");
    if (const XMLElement* a = e->FirstChildElement("axis")) {
      j.axis = vec(a, "xyz", Vec3::UnitX(), "joint '" + j.name + "' <axis>");
      if (j.type != JointType::kFixed && j.axis.norm() < 1e-9) {
        fail(a, "joint '" + j.name + "' has a zero axis");
      }
      if (j.axis.norm() > 0) j.axis.normalize();
    }
    if (const XMLElement* lim = e->FirstChildElement("limit")) {
      parse_limits(lim, j);
    } else if (j.type == JointType::kRevolute || j.type == JointType::kPrismatic) {
      fail(e, "joint '" + j.name + "' (" + type + ") has no <limit>; URDF requires one");
    }
    if (const XMLElement* mi = e->FirstChildElement("mimic")) {
      r.mimic_of = attr(mi, "joint", "joint '" + j.name + "' <mimic>");
      Mimic mm;
      mm.multiplier = number(mi, "multiplier", 1, "joint '" + j.name + "' <mimic>");
      mm.offset = number(mi, "offset", 0, "joint '" + j.name + "' <mimic>");
      j.mimic = mm;
    }
    return r;
  }

  void parse_limits(const XMLElement* lim, Joint& j) const {
    j.lower = number(lim, "lower", 0, "joint '" + j.name + "' <limit>");
    j.upper = number(lim, "upper", 0, "joint '" + j.name + "' <limit>");
    j.velocity = number(lim, "velocity", 0, "joint '" + j.name + "' <limit>");
    j.effort = number(lim, "effort", 0, "joint '" + j.name + "' <limit>");
    j.has_position_limits = j.type == JointType::kRevolute || j.type == JointType::kPrismatic;
    if (j.has_position_limits && j.lower > j.upper) {
      fail(lim, "joint '" + j.name + "' has lower limit " + std::to_string(j.lower) +
                    " above upper limit " + std::to_string(j.upper));
    }
  }

  // The tree's root: each link has at most one parent joint; exactly one root; no cycles.
  int single_root(const RobotModel& m, const std::vector<RawJoint>& raw) const {
    std::vector<int> parent_joint(m.links.size(), -1);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const int c = raw[i].j.child_link;
      if (parent_joint[c] >= 0) {
        fail(raw[i].elem, "link '" + m.links[c].name + "' is the child of two joints ('" +
                              raw[parent_joint[c]].j.name + "' and '" + raw[i].j.name +
                              "'): a URDF is a tree");
      }
      parent_joint[c] = static_cast<int>(i);
    }
    std::vector<int> roots;
    for (std::size_t l = 0; l < m.links.size(); ++l) {
      if (parent_joint[l] < 0) roots.push_back(static_cast<int>(l));
    }
    if (roots.empty()) {
      // Every link has a parent: walking up from any link must revisit one, on a cycle.
      std::vector<char> visited(m.links.size(), 0);
      int l = 0;
      while (!visited[l]) {
        visited[l] = 1;
        l = raw[parent_joint[l]].j.parent_link;
      }
      const RawJoint& on = raw[parent_joint[l]];
      fail(on.elem, "joint '" + on.j.name +
                        "' is on a cycle: no link is the root; a URDF is a "
                        "tree, so remove the joint that closes the loop");
    }
    if (roots.size() > 1) {
      throw InputError(name_ + ": " + std::to_string(roots.size()) + " root links ('" +
                       m.links[roots[0]].name + "', '" + m.links[roots[1]].name +
                       "', ...): every link but one must be the child of a joint");
    }
    return roots[0];
  }

  // The joints (indices into raw) in topological order by a walk from the root; links not
  // reached sit on a cycle.
  std::vector<int> topological_order(const RobotModel& m, const std::vector<RawJoint>& raw) const {
    std::vector<std::vector<int>> children(m.links.size());
    for (std::size_t i = 0; i < raw.size(); ++i)
      children[raw[i].j.parent_link].push_back(static_cast<int>(i));
    std::vector<int> order;
    std::vector<int> stack = {m.root_link};
    std::vector<char> seen(m.links.size(), 0);
    seen[m.root_link] = 1;
    while (!stack.empty()) {
      const int l = stack.back();
      stack.pop_back();
      for (auto it = children[l].rbegin(); it != children[l].rend(); ++it) {
        order.push_back(*it);
        const int c = raw[*it].j.child_link;
        if (seen[c]) fail(raw[*it].elem, "joint '" + raw[*it].j.name + "' closes a cycle");
        seen[c] = 1;
        stack.push_back(c);
      }
    }
    if (order.size() != raw.size()) {
      for (std::size_t i = 0; i < raw.size(); ++i) {
        if (!seen[raw[i].j.child_link])
          fail(raw[i].elem, "joint '" + raw[i].j.name + "' is on a cycle");
      }
    }
    return order;
  }

  // The joints into m in tree order, with the links' parent and child joints and the mimic
  // couplings' joint indices.
  void add_joints(RobotModel& m, const std::vector<RawJoint>& raw, const std::vector<int>& order,
                  const std::unordered_map<std::string, int>& joint_index) const {
    std::vector<int> new_index(raw.size());
    for (std::size_t k = 0; k < order.size(); ++k) new_index[order[k]] = static_cast<int>(k);
    for (int oi : order) m.joints.push_back(raw[oi].j);
    for (std::size_t k = 0; k < m.joints.size(); ++k) {
      Joint& j = m.joints[k];
      m.links[j.child_link].parent_joint = static_cast<int>(k);
      m.links[j.parent_link].child_joints.push_back(static_cast<int>(k));
      const std::string& of = raw[order[k]].mimic_of;
      if (!of.empty()) {
        auto it = joint_index.find(of);
        if (it == joint_index.end()) {
          fail(raw[order[k]].elem,
               "joint '" + j.name + "' mimics '" + of + "', which does not exist");
        }
        j.mimic->joint = new_index[it->second];
      }
    }
  }

  // Mimic chains must end at an independent joint.
  void check_mimic_chains(const RobotModel& m, const std::vector<RawJoint>& raw,
                          const std::vector<int>& order) const {
    for (std::size_t k = 0; k < m.joints.size(); ++k) {
      int x = static_cast<int>(k), hops = 0;
      while (m.joints[x].mimic && ++hops <= static_cast<int>(m.joints.size()))
        x = m.joints[x].mimic->joint;
      if (hops > static_cast<int>(m.joints.size())) {
        fail(raw[order[k]].elem, "joint '" + m.joints[k].name + "' is on a mimic cycle");
      }
    }
  }

  [[noreturn]] void fail(const XMLElement* e, const std::string& what) const {
    throw InputError(name_ + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
  }

  std::string attr(const XMLElement* e, const char* key, const std::string& where) const {
    const char* v = e->Attribute(key);
    if (v == nullptr || *v == '\0') fail(e, where + " has no '" + key + "' attribute");
    return v;
  }

  double number(const XMLElement* e, const char* key, double fallback,
                const std::string& where) const {
    const char* v = e->Attribute(key);
    if (v == nullptr) return fallback;
    char* end = nullptr;
    const double x = std::strtod(v, &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (end == v || (end && *end != '\0'))
      fail(e, where + " " + key + "='" + v + "' is not a number");
    if (!std::isfinite(x)) fail(e, where + " " + key + "='" + v + "' is not finite");
    return x;
  }

  Vec3 vec(const XMLElement* e, const char* key, const Vec3& fallback,
           const std::string& where) const {
    const char* v = e->Attribute(key);
    if (v == nullptr) return fallback;
    std::istringstream in(v);
    Vec3 out;
    std::string tok;
    for (int i = 0; i < 3; ++i) {
      if (!(in >> tok)) fail(e, where + " " + key + "='" + v + "' needs 3 numbers");
      char* end = nullptr;
      out[i] = std::strtod(tok.c_str(), &end);
      if (*end != '\0') fail(e, where + " " + key + "='" + v + "': '" + tok + "' is not a number");
      if (!std::isfinite(out[i])) fail(e, where + " " + key + "='" + v + "' is not finite");
    }
    if (in >> tok) fail(e, where + " " + key + "='" + v + "' has more than 3 numbers");
    return out;
  }

  Pose origin(const XMLElement* e, const std::string& where) const {
    Pose p = Pose::Identity();
    if (e == nullptr) return p;
    const Vec3 xyz = vec(e, "xyz", Vec3::Zero(), where + " <origin>");
    const Vec3 rpy = vec(e, "rpy", Vec3::Zero(), where + " <origin>");
    p.linear() =
        (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
         Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
            .toRotationMatrix();
    p.translation() = xyz;
    return p;
  }

  // The folder of package `name` from the settings' map or package path; empty if neither.
  fs::path package_folder(const std::string& name) const {
    if (auto it = settings_.packages.find(name); it != settings_.packages.end()) return it->second;
    std::error_code ec;
    for (const fs::path& dir : settings_.package_path) {
      if (fs::is_directory(dir / name, ec)) return dir / name;
      if (dir.filename() == name && fs::is_directory(dir, ec)) return dir;
    }
    return {};
  }

  fs::path resolve(const XMLElement* e, const std::string& file, Geometry& g) const {
    fs::path p;
    const std::string pkg = "package://";
    if (file.rfind(pkg, 0) == 0) {
      const std::string rest = file.substr(pkg.size());
      const auto slash = rest.find('/');
      const std::string package = rest.substr(0, slash);
      const std::string inner = slash == std::string::npos ? "" : rest.substr(slash + 1);
      if (package.empty() || package == "." || package == "..") {
        fail(e, "mesh '" + file + "': '" + package +
                    "' is not a package name; write package://NAME/path and map NAME with "
                    "--package NAME=DIR (or ROS_PACKAGE_PATH)");
      }
      g.package_root = package_folder(package);
      if (!g.package_root.empty()) {
        p = g.package_root / inner;
      } else {
        // Not mapped: try the URDF's folder and its parents, as `package/inner` and as
        // `inner` (descriptions often ship meshes next to the URDF).
        for (fs::path dir = base_; !dir.empty(); dir = dir.parent_path()) {
          for (const fs::path& cand : {dir / rest, dir / inner}) {
            if (std::error_code ec; fs::exists(cand, ec)) return cand;
          }
          if (dir == dir.parent_path()) break;
        }
        p = base_ / rest;
      }
    } else if (file.rfind("file://", 0) == 0) {
      p = file.substr(7);
    } else {
      p = fs::path(file).is_absolute() ? fs::path(file) : base_ / file;
    }
    if (std::error_code ec; settings_.require_meshes && !fs::exists(p, ec)) {
      fail(e, "mesh '" + file + "' not found (looked at " + p.string() +
                  "); map the package (--package NAME=DIR, ROS_PACKAGE_PATH) or fix the path");
    }
    return p;
  }

  Geometry geometry(const XMLElement* c, const std::string& link) const {
    Geometry g;
    g.source_line = c->GetLineNum();
    const std::string where = "link '" + link + "' <collision>";
    g.origin = origin(c->FirstChildElement("origin"), where);
    const XMLElement* ge = c->FirstChildElement("geometry");
    if (ge == nullptr) fail(c, where + " has no <geometry>");
    const XMLElement* s = ge->FirstChildElement();
    if (s == nullptr) fail(ge, where + " <geometry> is empty");
    const std::string kind = s->Name();
    if (kind == "box") {
      g.kind = Geometry::Kind::kBox;
      g.size = vec(s, "size", Vec3::Constant(-1), where + " <box>");
      if ((g.size.array() <= 0).any()) fail(s, where + " <box> needs a positive size='x y z'");
    } else if (kind == "cylinder") {
      g.kind = Geometry::Kind::kCylinder;
      g.radius = number(s, "radius", -1, where + " <cylinder>");
      g.length = number(s, "length", -1, where + " <cylinder>");
      if (g.radius <= 0 || g.length <= 0)
        fail(s, where + " <cylinder> needs positive radius and length");
    } else if (kind == "capsule") {  // extension (as in SDF/urdfdom forks): cylinder + caps
      g.kind = Geometry::Kind::kCapsule;
      g.radius = number(s, "radius", -1, where + " <capsule>");
      g.length = number(s, "length", -1, where + " <capsule>");
      if (g.radius <= 0 || g.length < 0)
        fail(s, where + " <capsule> needs a positive radius and a length >= 0");
    } else if (kind == "sphere") {
      g.kind = Geometry::Kind::kSphere;
      g.radius = number(s, "radius", -1, where + " <sphere>");
      if (g.radius <= 0) fail(s, where + " <sphere> needs a positive radius");
    } else if (kind == "mesh") {
      g.kind = Geometry::Kind::kMesh;
      g.mesh = resolve(s, attr(s, "filename", where + " <mesh>"), g);
      g.scale = vec(s, "scale", Vec3::Ones(), where + " <mesh>");
    } else {
      fail(s, where + " has unknown geometry <" + kind +
                  ">; use box, cylinder, sphere, capsule or mesh");
    }
    return g;
  }

  std::string name_;
  fs::path base_;
  const UrdfLoadSettings& settings_;
};

}  // namespace

RobotModel parse_urdf(std::string_view xml, std::string_view name, const fs::path& base_dir,
                      const UrdfLoadSettings& settings) {
  return Parser(name, base_dir, settings).parse(xml);
}

std::vector<fs::path> ros_package_path() {
  std::vector<fs::path> out;
  const char* env = std::getenv("ROS_PACKAGE_PATH");
  std::istringstream in(env ? env : "");
  for (std::string dir; std::getline(in, dir, ':');)
    if (!dir.empty()) out.emplace_back(dir);
  return out;
}

fs::path robot_folder(const fs::path& urdf) {
  const fs::path own = fs::absolute(urdf).parent_path();
  std::error_code ec;
  for (fs::path dir = own; !dir.empty(); dir = dir.parent_path()) {
    if (fs::is_regular_file(dir / "package.xml", ec)) return dir;
    if (dir == dir.parent_path()) break;
  }
  return own;
}

RobotModel load_urdf(const fs::path& path, const UrdfLoadSettings& settings) {
  if (std::error_code ec; fs::is_directory(path, ec))
    throw InputError(path.string() + ": is a folder, not a URDF file; give the .urdf file in it");
  // 64 MiB: far above any robot description (the meshes are separate files).
  const std::string xml = read_regular_file(path, "URDF", std::uintmax_t{64} << 20);
  RobotModel m = parse_urdf(xml, path.string(), fs::absolute(path).parent_path(), settings);
  m.source = path;
  return m;
}

}  // namespace pickplan::robot
