#include "pickplan/viewer/view_scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pickplan/collision/checker.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/rotation.hpp"
#include "pickplan/viewer/shapes.hpp"

namespace pickplan::viewer {

using nlohmann::json;
using robot::Pose;

std::array<float, 3> epsilon_color(double epsilon, double epsilon_max) {
  if (!std::isfinite(epsilon)) return {0.62f, 0.62f, 0.62f};
  const double t = std::clamp(epsilon_max > 0 ? epsilon / epsilon_max : 0.0, 0.0, 1.0);
  // Red #d6301f → yellow #ffd933 → green #1a9950 (the page's legend).
  const std::array<std::array<double, 3>, 3> stops{{{214 / 255., 48 / 255., 31 / 255.},
                                                    {255 / 255., 217 / 255., 51 / 255.},
                                                    {26 / 255., 153 / 255., 80 / 255.}}};
  const int k = t < 0.5 ? 0 : 1;
  const double u = t < 0.5 ? 2 * t : 2 * t - 1;
  std::array<float, 3> c{};
  for (int i = 0; i < 3; ++i)
    c[i] = static_cast<float>((1 - u) * stops[k][i] + u * stops[k + 1][i]);
  return c;
}

std::string hex_color(const std::array<float, 3>& c) {
  char buf[8];
  auto byte = [](float x) { return static_cast<int>(std::lround(std::clamp(x, 0.f, 1.f) * 255)); };
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(c[0]), byte(c[1]), byte(c[2]));
  return buf;
}

double contact_span(const std::vector<hand::HandContact>& contacts) {
  if (contacts.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  double best = 0;
  for (std::size_t i = 0; i < contacts.size(); ++i)
    for (std::size_t j = i + 1; j < contacts.size(); ++j)
      best = std::max(best, (contacts[i].point - contacts[j].point).norm());
  return best;
}

namespace {

// sRGB (what the page shows) → the linear factors glTF stores.
std::array<float, 4> linear_rgba(const std::array<float, 3>& srgb, float alpha) {
  std::array<float, 4> out{0, 0, 0, alpha};
  for (int i = 0; i < 3; ++i) {
    const double c = srgb[i];
    out[i] = static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  }
  return out;
}

NodeSpec node_at(const std::string& name, const Pose& p, int mesh = -1) {
  NodeSpec n;
  n.name = name;
  n.mesh = mesh;
  const Eigen::Quaterniond q = geometry::output_quaternion(p.linear());
  n.translation = {p.translation().x(), p.translation().y(), p.translation().z()};
  n.rotation = {q.x(), q.y(), q.z(), q.w()};
  return n;
}

json bounds_json(const geometry::Aabb& b) {
  if (b.empty()) return nullptr;
  return {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
}

void extend(geometry::Aabb& b, const MeshArrays& a, const Pose& p) {
  for (std::size_t i = 0; i + 2 < a.positions.size(); i += 3)
    b.extend(p * Eigen::Vector3d(a.positions[i], a.positions[i + 1], a.positions[i + 2]));
}

/// A robot model's link bodies, each as one triangle list in its link frame.
struct LinkMeshes {
  std::vector<int> link;
  std::vector<std::string> name;
  std::vector<MeshArrays> arrays;
};

LinkMeshes link_meshes(const robot::RobotModel& model) {
  LinkMeshes out;
  for (const auto& body : collision::make_robot_bodies(model, {}).bodies) {
    MeshArrays a;
    for (const auto& s : body.shapes) append(a, shape_arrays(s));
    if (a.indices.empty()) continue;
    out.link.push_back(body.link);
    out.name.push_back(body.name);
    out.arrays.push_back(std::move(a));
  }
  return out;
}

void check_q(const robot::RobotModel& m, const std::vector<double>& q, const std::string& what) {
  if (static_cast<int>(q.size()) != m.dof())
    throw InputError(what + ": " + std::to_string(q.size()) + " joint values for '" + m.name +
                     "', which has " + std::to_string(m.dof()) + " moving joints");
  for (double x : q)
    if (!std::isfinite(x)) throw InputError(what + ": a joint value is NaN or infinite");
}

class SceneWriter {
 public:
  explicit SceneWriter(const ViewContent& c) : c_(c) {}
  std::string write();

 private:
  int material(const std::string& name, const std::array<float, 3>& srgb, bool unlit,
               float alpha = 1.f) {
    MaterialSpec m;
    m.name = name;
    m.rgba = linear_rgba(srgb, alpha);
    m.unlit = unlit;
    m.blend = alpha < 1.f;
    m.double_sided = true;
    return b_.add_material(m);
  }
  int add_object();
  void add_grasps(int object_node);
  json grasp_meta(const ViewGrasp& g, const std::string& color, int node, int contacts_node);
  int add_contacts(const ViewGrasp& g, int object_node);
  void add_robot();
  void add_trajectory(const LinkMeshes& links, const std::vector<int>& nodes,
                      const std::vector<int>& q_index, std::vector<double> q);
  void add_scene();

  const ViewContent& c_;
  GltfBuilder b_;
  geometry::Aabb bounds_, object_bounds_;
  json meta_ = json::object();
  int contact_material_ = -1, cone_material_ = -1;
};

int SceneWriter::add_object() {
  const int node = b_.add_node(node_at("object", c_.object_pose));
  if (c_.object == nullptr) return node;
  const MeshArrays a = flat_arrays(*c_.object);
  if (a.indices.empty()) throw InputError(c_.object_name + ": the mesh has no triangle to show");
  const int mesh = b_.add_mesh("object", a, material("object", {0.45f, 0.62f, 0.85f}, false));
  const int shown = b_.add_node(node_at("object-mesh", Pose::Identity(), mesh));
  b_.add_child(node, shown);
  extend(object_bounds_, a, c_.object_pose);
  bounds_.extend(object_bounds_);
  meta_["object"] = {
      {"name", c_.object_name}, {"node", "object-mesh"}, {"triangles", c_.object->num_triangles()}};
  return node;
}

int SceneWriter::add_contacts(const ViewGrasp& g, int object_node) {
  const double scale = c_.object ? std::max(c_.object->bounds().diagonal(), 0.01) : 0.1;
  const double mu = c_.hand->friction, h = 0.25 * scale;
  MeshArrays dots, cones;
  for (const auto& ct : g.contacts) {
    // An icosahedron per contact point (20 triangles), a 12-sided cone opening out of the
    // object: a few hundred contacts stay small.
    append(dots, flat_arrays(geometry::make_icosphere(0.02 * scale, 0),
                             Pose(Eigen::Translation3d(ct.point))));
    append(cones, cone_arrays(ct.point, -ct.normal, h, mu * h, 12));
  }
  const int node = b_.add_node(node_at("contacts-" + std::to_string(g.index), Pose::Identity()));
  b_.add_child(object_node, node);
  if (g.contacts.empty()) return node;
  const std::string tag = std::to_string(g.index);
  const int dn = b_.add_node(node_at("contact-points-" + tag, Pose::Identity(),
                                     b_.add_mesh("contacts-" + tag, dots, contact_material_)));
  const int cn = b_.add_node(node_at("friction-cones-" + tag, Pose::Identity(),
                                     b_.add_mesh("cones-" + tag, cones, cone_material_)));
  b_.add_child(node, dn);
  b_.add_child(node, cn);
  return node;
}

json SceneWriter::grasp_meta(const ViewGrasp& g, const std::string& color, int node,
                             int contacts_node) {
  json contacts = json::array();
  for (const auto& ct : g.contacts)
    contacts.push_back({{"point_m", {ct.point.x(), ct.point.y(), ct.point.z()}},
                        {"normal", {ct.normal.x(), ct.normal.y(), ct.normal.z()}},
                        {"finger", ct.finger}});
  const double span = contact_span(g.contacts);
  const Eigen::Quaterniond q = geometry::output_quaternion(g.pose.linear());
  return {
      {"index", g.index},
      {"node", node},
      {"contacts_node", contacts_node},
      {"epsilon", std::isfinite(g.epsilon) ? json(g.epsilon) : json(nullptr)},
      {"force_closure", g.force_closure},
      {"width_m", std::isfinite(span) ? json(span) : json(nullptr)},
      {"color", color},
      {"position", {g.pose.translation().x(), g.pose.translation().y(), g.pose.translation().z()}},
      {"orientation", {q.x(), q.y(), q.z(), q.w()}},
      {"q", g.q},
      {"numbers", g.numbers},
      {"contacts", contacts}};
}

void SceneWriter::add_grasps(int object_node) {
  if (c_.grasps.empty()) return;
  if (c_.hand == nullptr) throw InputError("grasps to show need their hand");
  const hand::HandModel& hand = *c_.hand;
  const LinkMeshes links = link_meshes(hand.kinematics);
  if (links.arrays.empty())
    throw InputError("hand '" + hand.name + "': its URDF has no collision geometry to draw");
  double eps_max = 0;
  for (const auto& g : c_.grasps)
    if (std::isfinite(g.epsilon)) eps_max = std::max(eps_max, g.epsilon);
  contact_material_ = material("contact", {0.1f, 0.1f, 0.1f}, true);
  cone_material_ = material("friction cone", {1.f, 0.55f, 0.f}, true, 0.45f);
  std::vector<int> base_mesh(links.arrays.size(), -1);
  robot::RobotData data(hand.kinematics);
  json list = json::array();
  for (const auto& g : c_.grasps) {
    check_q(hand.kinematics, g.q, "grasp " + std::to_string(g.index));
    const auto srgb = epsilon_color(g.epsilon, eps_max);
    const int mat = material("grasp-" + std::to_string(g.index), srgb, true, 0.5f);
    robot::forward_kinematics(hand.kinematics, data, g.q);
    const Pose root = g.pose * hand.tcp.inverse() * data.link_poses[hand.palm_link].inverse();
    NodeSpec gn = node_at("grasp-" + std::to_string(g.index), root);
    gn.extras = {{"grasp", list.size()}};
    const int node = b_.add_node(gn);
    b_.add_child(object_node, node);
    for (std::size_t k = 0; k < links.arrays.size(); ++k) {
      const int mesh =
          base_mesh[k] < 0
              ? (base_mesh[k] = b_.add_mesh("hand-" + links.name[k], links.arrays[k], mat))
              : b_.add_mesh_variant(base_mesh[k], mat);
      const Pose lp = data.link_poses[static_cast<std::size_t>(links.link[k])];
      NodeSpec ln = node_at("grasp-" + std::to_string(g.index) + "-" + links.name[k], lp, mesh);
      ln.extras = {{"grasp", list.size()}};
      const int child = b_.add_node(ln);
      b_.add_child(node, child);
      extend(bounds_, links.arrays[k], c_.object_pose * root * lp);
    }
    const int contacts = add_contacts(g, object_node);
    list.push_back(grasp_meta(g, hex_color(srgb), node, contacts));
  }
  meta_["hand"] = {{"name", hand.name}, {"friction", hand.friction}};
  meta_["epsilon_max"] = eps_max;
  meta_["grasps"] = list;
}

// The q index of each joint a trajectory names; InputError for one the robot does not move.
std::vector<int> trajectory_q_index(const robot::RobotModel& m, const robot::JointTrajectory& t) {
  std::vector<int> out;
  for (const auto& name : t.joint_names) {
    const int j = m.find_joint(name);
    if (j < 0 || m.joints[static_cast<std::size_t>(j)].q_index < 0)
      throw InputError("--trajectory: joint '" + name + "' is not a moving joint of robot '" +
                       m.name + "' (a trajectory of another robot?)");
    out.push_back(m.joints[static_cast<std::size_t>(j)].q_index);
  }
  return out;
}

// q with the trajectory's joints at time `time`.
void trajectory_q(const robot::JointTrajectory& t, const std::vector<int>& q_index, double time,
                  std::vector<double>& q) {
  std::vector<double> at(t.joint_names.size());
  robot::sample_positions(t, time, at);
  for (std::size_t i = 0; i < at.size(); ++i) q[static_cast<std::size_t>(q_index[i])] = at[i];
}

void SceneWriter::add_robot() {
  if (c_.robot == nullptr) return;
  const robot::RobotModel& m = *c_.robot;
  std::vector<double> q = c_.q.empty() ? std::vector<double>(m.dof(), 0.0) : c_.q;
  check_q(m, q, "--q");
  std::vector<int> q_index;
  if (c_.trajectory != nullptr) {  // the robot stands at the trajectory's start
    q_index = trajectory_q_index(m, *c_.trajectory);
    trajectory_q(*c_.trajectory, q_index, 0, q);
  }
  const LinkMeshes links = link_meshes(m);
  robot::RobotData data(m);
  robot::forward_kinematics(m, data, q);
  const int root = b_.add_node(node_at("robot", Pose::Identity()));
  const int mat = material("robot", {0.92f, 0.92f, 0.9f}, false);
  std::vector<int> nodes;
  for (std::size_t k = 0; k < links.arrays.size(); ++k) {
    const Pose lp = data.link_poses[static_cast<std::size_t>(links.link[k])];
    const int mesh = b_.add_mesh("robot-" + links.name[k], links.arrays[k], mat);
    nodes.push_back(b_.add_node(node_at("robot-" + links.name[k], lp, mesh)));
    b_.add_child(root, nodes.back());
    extend(bounds_, links.arrays[k], lp);
  }
  json names = json::array();
  for (int j : m.q_joints) names.push_back(m.joints[static_cast<std::size_t>(j)].name);
  meta_["robot"] = {{"name", m.name}, {"joint_names", names}, {"q", q}};
  if (c_.trajectory != nullptr) add_trajectory(links, nodes, q_index, q);
}

void SceneWriter::add_trajectory(const LinkMeshes& links, const std::vector<int>& nodes,
                                 const std::vector<int>& q_index, std::vector<double> q) {
  const robot::RobotModel& m = *c_.robot;
  const auto& t = *c_.trajectory;
  robot::RobotData data(m);
  const double T = t.duration();
  const int samples = std::clamp(static_cast<int>(std::ceil(T * 30)) + 1, 2, 3000);
  std::vector<NodeTrack> tracks(links.arrays.size());
  for (int s = 0; s < samples; ++s) {
    const double time = T * s / (samples - 1);
    trajectory_q(t, q_index, time, q);
    robot::forward_kinematics(m, data, q);
    for (std::size_t k = 0; k < links.arrays.size(); ++k) {
      const Pose lp = data.link_poses[static_cast<std::size_t>(links.link[k])];
      const Eigen::Quaterniond r = geometry::output_quaternion(lp.linear());
      const Eigen::Vector3f p = lp.translation().cast<float>();
      tracks[k].node = nodes[k];
      tracks[k].times.push_back(static_cast<float>(time));
      tracks[k].translations.push_back({p.x(), p.y(), p.z()});
      tracks[k].rotations.push_back({static_cast<float>(r.x()), static_cast<float>(r.y()),
                                     static_cast<float>(r.z()), static_cast<float>(r.w())});
      extend(bounds_, links.arrays[k], lp);
    }
  }
  b_.add_animation("trajectory", tracks);
  meta_["trajectory"] = {
      {"duration_s", T}, {"points", t.points.size()}, {"joint_names", t.joint_names}};
}

void SceneWriter::add_scene() {
  if (c_.scene == nullptr) return;
  const int mat = material("obstacle", {0.7f, 0.55f, 0.38f}, false);
  const int root = b_.add_node(node_at("scene", Pose::Identity()));
  json names = json::array();
  for (const auto& o : c_.scene->objects) {
    MeshArrays a;
    for (const auto& s : o.shapes) append(a, shape_arrays(s));
    if (a.indices.empty()) continue;
    const int node = b_.add_node(
        node_at("scene-" + o.name, Pose::Identity(), b_.add_mesh("scene-" + o.name, a, mat)));
    b_.add_child(root, node);
    extend(bounds_, a, Pose::Identity());
    names.push_back(o.name);
  }
  meta_["scene"] = {{"objects", names}};
}

std::string SceneWriter::write() {
  const int object = add_object();
  add_grasps(object);
  add_robot();
  add_scene();
  if (bounds_.empty())
    throw InputError("nothing to show: give an object, grasps, a robot or a scene");
  meta_["title"] = c_.title;
  meta_["bounds"] = bounds_json(bounds_);
  meta_["object_bounds"] = bounds_json(object_bounds_);
  meta_["format"] = "pickplan-view";
  meta_["version"] = 1;
  b_.set_scene_extras({{"pickplan", meta_}});
  return b_.glb();
}

}  // namespace

std::string build_view_glb(const ViewContent& content) { return SceneWriter(content).write(); }

}  // namespace pickplan::viewer
