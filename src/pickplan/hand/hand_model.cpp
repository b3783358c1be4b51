#include "pickplan/core/input_file.hpp"
#include "pickplan/hand/hand_model.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>

#include "pickplan/core/error.hpp"
#include "pickplan/core/suggest.hpp"

#ifndef PICKPLAN_DATA_DIR
#define PICKPLAN_DATA_DIR ""
#endif

namespace pickplan::hand {
namespace {

namespace fs = std::filesystem;

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& field,
                         const std::string& what) const {
    std::string where = file_;
    if (n.IsDefined() && n.Mark().line >= 0) where += ":" + std::to_string(n.Mark().line + 1);
    throw InputError(where + ": " + (field.empty() ? "" : field + ": ") + what);
  }
  YAML::Node need(const YAML::Node& parent, const char* key, const std::string& field) const {
    const YAML::Node n = parent[key];
    if (!n) fail(parent, field.empty() ? key : field + "." + key, "missing (required)");
    return n;
  }
  /// A mapping whose keys are distinct scalars; `known` (when not empty) lists the keys it may
  /// have, and an unknown key fails naming the nearest known one.
  const YAML::Node& map(const YAML::Node& n, const std::string& field,
                        const std::vector<std::string>& known, const std::string& shape) const {
    if (!n.IsMap()) fail(n, field, "expected a mapping " + shape);
    std::vector<std::string> seen;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(kv.first, field, "keys must be names");
      const std::string key = kv.first.Scalar();
      const std::string kf = field.empty() ? key : field + "." + key;
      if (std::find(seen.begin(), seen.end(), key) != seen.end())
        fail(kv.first, kf, "given twice (keep one)");
      seen.push_back(key);
      if (!known.empty() && std::find(known.begin(), known.end(), key) == known.end())
        fail(kv.first, kf,
             "unknown key" + did_you_mean(key, known) + " (known: " + join_names(known) + ")");
    }
    return n;
  }
  const YAML::Node& seq(const YAML::Node& n, const std::string& field,
                        const std::string& shape) const {
    if (!n.IsSequence()) fail(n, field, "expected a list " + shape);
    return n;
  }
  double number(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected a number");
    const std::string s = n.Scalar();
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') fail(n, field, "'" + s + "' is not a number");
    if (!std::isfinite(x)) fail(n, field, "'" + s + "' is not finite");
    return x;
  }
  /// A number in [lo, hi]; `hint` says what the range means.
  double number_in(const YAML::Node& n, const std::string& field, double lo, double hi,
                   const std::string& hint) const {
    const double x = number(n, field);
    if (x < lo || x > hi) fail(n, field, "'" + n.Scalar() + "' is out of range: " + hint);
    return x;
  }
  std::string text(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, field, "expected a non-empty string");
    return n.Scalar();
  }
  Vec3 vec3(const YAML::Node& n, const std::string& field) const {
    if (n.IsSequence() && n.size() == 3) {
      return {number(n[0], field + "[0]"), number(n[1], field + "[1]"),
              number(n[2], field + "[2]")};
    }
    if (n.IsMap()) {
      map(n, field, {"x", "y", "z"}, "{x:, y:, z:}");
      return {number(need(n, "x", field), field + ".x"), number(need(n, "y", field), field + ".y"),
              number(need(n, "z", field), field + ".z")};
    }
    fail(n, field, "expected [x, y, z] or {x:, y:, z:}");
  }
  Pose pose(const YAML::Node& n, const std::string& field) const {
    Pose p = Pose::Identity();
    if (n["position"]) p.translation() = vec3(n["position"], field + ".position");
    if (p.translation().norm() > kMaxTcpOffset)
      fail(n["position"], field + ".position",
           "more than 1 m from its parent link: probably millimetres; hand files are in metres");
    if (const YAML::Node o = n["orientation"]) {
      const std::string of = field + ".orientation";
      map(o, of, {"x", "y", "z", "w"}, "{x:, y:, z:, w:}");
      Eigen::Quaterniond q(number(need(o, "w", of), of + ".w"), number(need(o, "x", of), of + ".x"),
                           number(need(o, "y", of), of + ".y"),
                           number(need(o, "z", of), of + ".z"));
      if (std::abs(q.norm() - 1.0) > 1e-6) fail(o, of, "quaternion is not unit length");
      p.linear() = q.normalized().toRotationMatrix();
    }
    return p;
  }
  const std::string& file() const { return file_; }

 private:
  static constexpr double kMaxTcpOffset = 1.0;  // m
  std::string file_;
};

}  // namespace

const std::vector<double>& HandModel::preshape(const std::string& n) const {
  auto it = preshapes.find(n);
  if (it == preshapes.end()) {
    std::vector<std::string> known;
    for (const auto& [k, v] : preshapes) known.push_back(k);
    throw InputError("hand '" + name + "' has no preshape '" + n + "'" + did_you_mean(n, known) +
                     " (it has: " + join_names(known) + ")");
  }
  return it->second;
}

int finger_root(const robot::RobotModel& K, int palm_link, int link) {
  if (link < 0) return -1;
  for (const int j : robot::joints_to_root(K, link)) {
    if (K.joints[j].parent_link == palm_link) return K.joints[j].child_link;
  }
  return -1;  // reached the root without meeting the palm
}

double closed_aperture(const HandModel& hand) {
  const auto& K = hand.kinematics;
  if (hand.closing.empty()) return 0;
  for (const auto& cj : hand.closing) {
    if (K.joints[K.q_joints[cj.q_index]].type != robot::JointType::kPrismatic) return 0;
  }
  double travel = 0;
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    if (K.joints[j].type != robot::JointType::kPrismatic) continue;
    const robot::JointDriver d = K.driver(static_cast<int>(j));
    bool closing = false;
    for (const auto& cj : hand.closing) closing |= d.q >= 0 && cj.q_index == d.q;
    if (!closing) continue;
    const auto& D = K.joints[K.q_joints[d.q]];
    if (!D.has_position_limits) return 0;
    travel += std::abs(d.gain) * (D.upper - D.lower);
  }
  return std::max(0.0, hand.max_aperture - travel);
}

namespace {

// One hand file, read section by section into `h` (the URDF first: every later section names
// its joints and links).
class HandFileParser {
 public:
  HandFileParser(const fs::path& yaml, const YAML::Node& root, HandModel& h)
      : r_(yaml.string()), root_(root), h_(h), yaml_(yaml) {}

  void parse() {
    r_.map(root_, "",
           {"name", "urdf", "tcp", "approach", "closing", "preshapes", "default_preshape",
            "eigengrasps", "max_aperture", "contact", "grasp_types", "mount"},
           "(name:, urdf:, tcp:, ...)");
    h_.yaml = yaml_;
    h_.name = r_.text(r_.need(root_, "name", ""), "name");
    read_urdf();
    read_tcp();
    read_closing();
    read_preshapes();
    read_default_preshape();
    read_eigengrasps();
    h_.max_aperture = r_.number(r_.need(root_, "max_aperture", ""), "max_aperture");
    if (!(h_.max_aperture > 0) || h_.max_aperture > 1.0)
      r_.fail(root_["max_aperture"], "max_aperture", "must be in (0, 1] metres");
    read_contact();
    read_mount();
    if (const YAML::Node g = root_["grasp_types"]) {
      for (const auto& t : r_.seq(g, "grasp_types", "[name, ...]"))
        h_.grasp_types.push_back(r_.text(t, "grasp_types"));
    }
  }

 private:
  const robot::RobotModel& K() const { return h_.kinematics; }

  void read_urdf() {
    urdf_ = fs::absolute(yaml_).parent_path() / r_.text(r_.need(root_, "urdf", ""), "urdf");
    try {
      h_.kinematics = robot::load_urdf(urdf_);
    } catch (const InputError& e) {
      r_.fail(root_["urdf"], "urdf", e.what());
    }
  }

  void read_tcp() {
    const YAML::Node tcp = r_.need(root_, "tcp", "");
    r_.map(tcp, "tcp", {"parent", "position", "orientation"}, "{parent:, position:, orientation:}");
    const std::string palm = r_.text(r_.need(tcp, "parent", "tcp"), "tcp.parent");
    h_.palm_link = K().find_link(palm);
    if (h_.palm_link < 0)
      r_.fail(tcp["parent"], "tcp.parent", "link '" + palm + "' is not in " + urdf_.string());
    h_.tcp = r_.pose(tcp, "tcp");
    if (const YAML::Node a = root_["approach"]) {
      const Vec3 ax = r_.vec3(a, "approach");
      if ((ax.normalized() - Vec3::UnitZ()).norm() > 1e-9) {
        r_.fail(a, "approach",
                "must be [0, 0, 1]: the TCP's z axis is the approach direction "
                "(rotate tcp.orientation instead)");
      }
    }
  }

  // The q index of an independent joint named by the scalar `n`.
  int joint_q(const YAML::Node& n, const std::string& field) const {
    const std::string jn = r_.text(n, field);
    const int j = K().find_joint(jn);
    if (j < 0) {
      std::vector<std::string> names;
      for (const auto& J : K().joints) names.push_back(J.name);
      r_.fail(n, field, "joint '" + jn + "' is not in " + urdf_.string() + did_you_mean(jn, names));
    }
    if (K().joints[j].q_index < 0)
      r_.fail(n, field, "joint '" + jn + "' is fixed or a mimic joint; name the joint it follows");
    return K().joints[j].q_index;
  }

  void read_closing() {
    const YAML::Node closing = r_.need(root_, "closing", "");
    r_.seq(closing, "closing", "of joints ({joint:, direction:, ratio:})");
    if (closing.size() == 0) r_.fail(closing, "closing", "expected a list of joints");
    for (std::size_t i = 0; i < closing.size(); ++i) {
      const std::string f = "closing[" + std::to_string(i) + "]";
      const YAML::Node e = closing[i];
      r_.map(e, f, {"joint", "direction", "ratio"}, "{joint:, direction:, ratio:}");
      ClosingJoint c;
      c.q_index = joint_q(r_.need(e, "joint", f), f + ".joint");
      c.name = e["joint"].Scalar();
      for (std::size_t k = 0; k < h_.closing.size(); ++k) {
        if (h_.closing[k].q_index == c.q_index)
          r_.fail(e["joint"], f + ".joint",
                  "joint '" + c.name + "' is already closing[" + std::to_string(k) +
                      "] (list each joint once; set its ratio there)");
      }
      if (e["direction"]) {
        c.direction = r_.number(e["direction"], f + ".direction");
        if (c.direction != 1 && c.direction != -1)
          r_.fail(e["direction"], f + ".direction", "must be 1 or -1");
      }
      if (e["ratio"])
        c.ratio = r_.number_in(e["ratio"], f + ".ratio", kMinRatio, kMaxRatio,
                               "the coupling speed ratio must be in [0.001, 1000]");
      h_.closing.push_back(c);
    }
  }

  void read_preshapes() {
    const YAML::Node pre = r_.need(root_, "preshapes", "");
    r_.map(pre, "preshapes", {}, "name: {joint: value, ...}");
    if (pre.size() == 0) r_.fail(pre, "preshapes", "expected name: {joint: value, ...}");
    for (const auto& kv : pre) read_preshape(kv.first.Scalar(), kv.second);
  }

  void read_preshape(const std::string& pn, const YAML::Node& node) {
    const std::string f = "preshapes." + pn;
    r_.map(node, f, {}, "{joint: value, ...}");
    // Extended form: {joints: {joint: value, ...}, close: [joint, ...], grip: power|precision,
    // type: taxonomy entry}.
    PreshapeSemantics sem;
    YAML::Node values = node;
    if (node["joints"]) {
      r_.map(node, f, {"joints", "close", "grip", "type"}, "{joints:, close:, grip:, type:}");
      values.reset(node["joints"]);  // (operator= would overwrite node itself)
      sem = read_semantics(node, f);
    }
    r_.map(values, node["joints"] ? f + ".joints" : f, {}, "{joint: value, ...}");
    std::vector<double> q(K().dof(), 0.0);
    std::vector<char> set(K().dof(), 0);
    for (const auto& jv : values) {
      const int qi = joint_q(jv.first, f);
      const auto& J = K().joints[K().q_joints[qi]];
      const std::string jf = f + "." + jv.first.Scalar();
      const double v = r_.number(jv.second, jf);
      if (J.has_position_limits && (v < J.lower - 1e-12 || v > J.upper + 1e-12)) {
        r_.fail(jv.second, jf,
                std::to_string(v) + " is outside the joint limits [" + std::to_string(J.lower) +
                    ", " + std::to_string(J.upper) + "]");
      }
      q[qi] = v;
      set[qi] = 1;
    }
    for (int i = 0; i < K().dof(); ++i) {
      if (!set[i]) {
        r_.fail(node, f,
                "no value for joint '" + K().joints[K().q_joints[i]].name +
                    "' (give every independent joint)");
      }
    }
    h_.preshapes[pn] = q;
    h_.preshape_semantics[pn] = sem;
  }

  void read_default_preshape() {
    const YAML::Node d = root_["default_preshape"];
    if (!d) return;
    const std::string name = r_.text(d, "default_preshape");
    if (!h_.preshapes.contains(name)) {
      std::vector<std::string> known;
      for (const auto& [k, v] : h_.preshapes) known.push_back(k);
      r_.fail(d, "default_preshape",
              "'" + name + "' is not one of preshapes:" + did_you_mean(name, known) +
                  " (known: " + join_names(known) + ")");
    }
    h_.default_preshape = name;
  }

  PreshapeSemantics read_semantics(const YAML::Node& node, const std::string& f) const {
    PreshapeSemantics sem;
    if (const YAML::Node c = node["close"]) {
      r_.seq(c, f + ".close", "of closing joints");
      if (c.size() == 0) r_.fail(c, f + ".close", "expected a non-empty list of closing joints");
      for (std::size_t i = 0; i < c.size(); ++i) {
        const std::string cf = f + ".close[" + std::to_string(i) + "]";
        const int qi = joint_q(c[i], cf);
        int entry = -1;
        for (std::size_t k = 0; k < h_.closing.size(); ++k) {
          if (h_.closing[k].q_index == qi) entry = static_cast<int>(k);
        }
        if (entry < 0) r_.fail(c[i], cf, "joint '" + c[i].Scalar() + "' is not in closing:");
        sem.close.push_back(entry);
      }
    }
    if (const YAML::Node g = node["grip"]) {
      const std::string gs = r_.text(g, f + ".grip");
      if (gs != "power" && gs != "precision")
        r_.fail(g, f + ".grip", "'" + gs + "': use power or precision");
      sem.precision = gs == "precision";
    }
    if (node["type"]) sem.grasp_type = r_.text(node["type"], f + ".type");
    return sem;
  }

  void read_eigengrasps() {
    const YAML::Node eg = root_["eigengrasps"];
    if (!eg) return;
    r_.seq(eg, "eigengrasps", "of {joint: value, ...}");
    for (std::size_t i = 0; i < eg.size(); ++i) {
      const std::string f = "eigengrasps[" + std::to_string(i) + "]";
      std::vector<double> v(K().dof(), 0.0);
      const YAML::Node e = eg[i];
      for (const auto& jv : r_.map(e, f, {}, "{joint: value, ...}"))
        v[joint_q(jv.first, f)] = r_.number(jv.second, f + "." + jv.first.Scalar());
      h_.eigengrasps.push_back(v);
    }
  }

  void read_contact() {
    const YAML::Node c = root_["contact"];
    if (!c) return;
    r_.map(c, "contact", {"material", "friction", "model", "torsional_friction", "pad_compliance"},
           "{material:, friction:, model:, torsional_friction:, pad_compliance:}");
    if (c["material"]) h_.material = r_.text(c["material"], "contact.material");
    if (c["friction"])
      h_.friction = r_.number_in(c["friction"], "contact.friction", 0, kMaxFriction,
                                 "the friction coefficient must be in [0, 5] (rubber is about 1)");
    if (c["model"]) {
      const std::string m = r_.text(c["model"], "contact.model");
      if (m == "point") {
        h_.contact = ContactKind::kPoint;
      } else if (m == "soft_finger") {
        h_.contact = ContactKind::kSoftFinger;
      } else {
        r_.fail(
            c["model"], "contact.model",
            "'" + m + "': use point or soft_finger" + did_you_mean(m, {"point", "soft_finger"}));
      }
    }
    if (c["torsional_friction"])
      h_.torsional_friction =
          r_.number_in(c["torsional_friction"], "contact.torsional_friction", 0,
                       kMaxTorsionalFriction, "γ must be in [0, 0.1] metres (a few mm is typical)");
    if (c["pad_compliance"])
      h_.pad_compliance = r_.number_in(c["pad_compliance"], "contact.pad_compliance", 0, 0.02,
                                       "must be in [0, 0.02] metres");
  }

  void read_mount() {
    const YAML::Node m = root_["mount"];
    if (!m) return;
    r_.map(m, "mount", {"parent_link", "pose", "joints"}, "{parent_link:, pose:, joints:}");
    h_.mount.parent_link = r_.text(r_.need(m, "parent_link", "mount"), "mount.parent_link");
    if (const YAML::Node p = m["pose"]) {
      r_.map(p, "mount.pose", {"position", "orientation"}, "{position:, orientation:}");
      h_.mount.pose = r_.pose(p, "mount.pose");
    }
    const YAML::Node js = m["joints"];
    if (!js) return;
    r_.map(js, "mount.joints", {}, "{hand joint: robot joint, ...}");
    std::vector<std::string> moving, robot_names;
    for (const auto& J : K().joints)
      if (J.type != robot::JointType::kFixed) moving.push_back(J.name);
    for (const auto& kv : js) {
      const std::string jn = kv.first.Scalar();
      const std::string f = "mount.joints." + jn;
      if (std::find(moving.begin(), moving.end(), jn) == moving.end())
        r_.fail(kv.first, f,
                "'" + jn + "' is not a moving joint of " + urdf_.string() +
                    did_you_mean(jn, moving) + " (its moving joints: " + join_names(moving) + ")");
      const std::string rn = r_.text(kv.second, f);
      if (std::find(robot_names.begin(), robot_names.end(), rn) != robot_names.end())
        r_.fail(kv.second, f, "robot joint '" + rn + "' is named twice (one hand joint each)");
      robot_names.push_back(rn);
      h_.mount.joints[jn] = rn;
    }
  }

  static constexpr double kMinRatio = 1e-3, kMaxRatio = 1e3;
  static constexpr double kMaxFriction = 5;
  static constexpr double kMaxTorsionalFriction = 0.1;  // m

  Reader r_;
  const YAML::Node& root_;
  HandModel& h_;
  fs::path yaml_;
  fs::path urdf_;
};

}  // namespace

HandModel load_hand(const fs::path& yaml) {
  const std::string file = yaml.string();
  if (std::error_code ec; fs::is_directory(yaml, ec))
    throw InputError(file +
                     ": is a folder, not a hand file; give its .yaml file (or a shipped "
                     "hand's name: pickplan hand list)");
  // 4 MiB: a hand file is a page of YAML.
  const std::string text = read_regular_file(yaml, "hand file", std::uintmax_t{4} << 20);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(file + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  HandModel h;
  try {
    HandFileParser(yaml, root, h).parse();
  } catch (const YAML::Exception& e) {  // a node of a type no check above expected
    const std::string line = e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : "";
    throw InputError(file + line + ": " + e.msg + " (see docs/hands.md for the format)");
  }
  return h;
}

namespace {

// The shipped hands' folder: $PICKPLAN_DATA/hands, else share/pickplan/hands beside the
// installed executable (bin/../share/pickplan), else the source tree's data/hands.
fs::path shipped_hands_dir() {
  std::error_code ec;
  if (const char* env = std::getenv("PICKPLAN_DATA"); env != nullptr && *env != '\0') {
    if (fs::is_directory(fs::path(env) / "hands", ec)) return fs::path(env) / "hands";
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "pickplan" / "hands";
    if (fs::is_directory(installed, ec)) return installed;
  }
  return fs::path(PICKPLAN_DATA_DIR) / "hands";
}

}  // namespace

std::map<std::string, fs::path> shipped_hands() {
  const fs::path dir = shipped_hands_dir();
  std::map<std::string, fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_directory()) continue;
    const fs::path y = e.path() / (e.path().filename().string() + ".yaml");
    if (fs::exists(y)) out[e.path().filename().string()] = y;
  }
  return out;
}

namespace {

struct HandRegistry {
  std::mutex mutex;
  std::map<std::string, HandFactory> kinds;
};

HandRegistry& hand_registry() {
  static HandRegistry r;
  return r;
}

HandFactory registered_hand(const std::string& name) {
  HandRegistry& r = hand_registry();
  const std::lock_guard lock(r.mutex);
  const auto it = r.kinds.find(name);
  return it != r.kinds.end() ? it->second : HandFactory();
}

}  // namespace

void register_hand(const std::string& name, HandFactory factory) {
  if (name.empty()) throw InputError("register_hand: the name is empty");
  if (!factory) throw InputError("register_hand('" + name + "'): no factory");
  if (shipped_hands().count(name) != 0) {
    throw InputError("hand '" + name + "' is already a shipped hand (data/hands/" + name + ")");
  }
  HandRegistry& r = hand_registry();
  const std::lock_guard lock(r.mutex);
  if (!r.kinds.emplace(name, std::move(factory)).second) {
    throw InputError("hand '" + name + "' is already registered");
  }
}

std::vector<std::string> hand_names() {
  std::vector<std::string> names;
  for (const auto& [name, file] : shipped_hands()) names.push_back(name);
  {
    HandRegistry& r = hand_registry();
    const std::lock_guard lock(r.mutex);
    for (const auto& [name, factory] : r.kinds) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

HandModel load_hand_by_name(const std::string& name_or_path) {
  const auto shipped = shipped_hands();
  auto it = shipped.find(name_or_path);
  if (it != shipped.end()) return load_hand(it->second);
  if (const HandFactory make = registered_hand(name_or_path)) return make();
  if (fs::exists(name_or_path)) return load_hand(name_or_path);
  const std::vector<std::string> names = hand_names();
  throw InputError(
      "hand '" + name_or_path + "' is neither a known hand (" +
      (names.empty() ? std::string("none found; set PICKPLAN_DATA") : join_names(names)) +
      ") nor a YAML file" + did_you_mean(name_or_path, names));
}

}  // namespace pickplan::hand
