#include "pickplan/collision/mbm.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"

namespace pickplan::collision {
namespace {

std::string read_file(const std::filesystem::path& path) {
  return read_regular_file(path, "MoveIt YAML");
}

// Context for error messages: file name + the YAML line of a node.
struct Ctx {
  std::string file;
  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& what) const {
    std::ostringstream os;
    os << file;
    if (at.IsDefined() && at.Mark().line >= 0) os << ":" << at.Mark().line + 1;
    os << ": " << field << ": " << what;
    throw InputError(os.str());
  }
};

YAML::Node parse_yaml(std::string_view text, const std::string& name) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << name << ":" << e.mark.line + 1 << ": malformed YAML: " << e.msg;
    throw InputError(os.str());
  }
}

YAML::Node require(const Ctx& c, const YAML::Node& parent, const char* key,
                   const std::string& field) {
  if (!parent.IsMap()) c.fail(parent, field, "expected a map with key '" + std::string(key) + "'");
  YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull()) c.fail(parent, field + "." + key, "missing field (add it)");
  return n;
}

double number(const Ctx& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) c.fail(n, field, "expected a number");
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    c.fail(n, field, "'" + n.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v)) c.fail(n, field, "value is NaN or infinite; give a finite number");
  return v;
}

std::vector<double> numbers(const Ctx& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsSequence()) c.fail(n, field, "expected a list of numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < n.size(); ++i)
    v.push_back(number(c, n[i], field + "[" + std::to_string(i) + "]"));
  return v;
}

// [x, y, z] or {x:, y:, z:}; with w for quaternions ([x, y, z, w]).
std::vector<double> vec_field(const Ctx& c, const YAML::Node& n, const std::string& field,
                              bool quaternion) {
  const std::size_t k = quaternion ? 4 : 3;
  if (n.IsSequence()) {
    auto v = numbers(c, n, field);
    if (v.size() != k)
      c.fail(n, field,
             "expected " + std::to_string(k) + " numbers, got " + std::to_string(v.size()));
    return v;
  }
  if (n.IsMap()) {
    static const char* names[] = {"x", "y", "z", "w"};
    std::vector<double> v;
    for (std::size_t i = 0; i < k; ++i)
      v.push_back(number(c, require(c, n, names[i], field), field + "." + names[i]));
    return v;
  }
  c.fail(n, field,
         quaternion ? "expected [x, y, z, w] or {x:, y:, z:, w:}"
                    : "expected [x, y, z] or {x:, y:, z:}");
}

Pose pose_field(const Ctx& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsMap())
    c.fail(n, field, "expected a pose {position: [x, y, z], orientation: [x, y, z, w]}");
  const auto p = vec_field(c, require(c, n, "position", field), field + ".position", false);
  const auto q = vec_field(c, require(c, n, "orientation", field), field + ".orientation", true);
  Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  const double norm = quat.norm();
  if (!(norm > 1e-9))
    c.fail(n["orientation"], field + ".orientation", "zero quaternion; use [0, 0, 0, 1] for none");
  quat.normalize();
  Pose T = Pose::Identity();
  T.linear() = quat.toRotationMatrix();
  T.translation() = Vec3(p[0], p[1], p[2]);
  return T;
}

Shape primitive(const Ctx& c, const YAML::Node& n, const std::string& field) {
  const YAML::Node type = require(c, n, "type", field);
  if (!type.IsScalar()) c.fail(type, field + ".type", "expected a shape type name");
  std::string t = type.Scalar();
  for (auto& ch : t) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  // shape_msgs/SolidPrimitive also allows the numeric constants 1..4.
  if (t == "1") t = "box";
  if (t == "2") t = "sphere";
  if (t == "3") t = "cylinder";
  if (t == "4") t = "cone";
  const YAML::Node dn = require(c, n, "dimensions", field);
  const auto d = numbers(c, dn, field + ".dimensions");
  auto need = [&](std::size_t k, const char* what) {
    if (d.size() != k)
      c.fail(dn, field + ".dimensions",
             t + " needs " + std::to_string(k) + " dimensions " + what + ", got " +
                 std::to_string(d.size()));
    for (double v : d)
      if (v < 0) c.fail(dn, field + ".dimensions", "negative dimension");
  };
  if (t == "box") {
    need(3, "[x, y, z]");
    return Shape::box(Vec3(d[0], d[1], d[2]));
  }
  if (t == "cylinder") {
    need(2, "[height, radius]");
    return Shape::cylinder(d[1], d[0]);
  }
  if (t == "sphere") {
    need(1, "[radius]");
    return Shape::sphere(d[0]);
  }
  c.fail(type, field + ".type",
         "unsupported primitive type '" + type.Scalar() + "' (supported: box, cylinder, sphere)");
}

Shape mesh_msg(const Ctx& c, const YAML::Node& n, const std::string& field) {
  const YAML::Node vn = require(c, n, "vertices", field);
  const YAML::Node tn = require(c, n, "triangles", field);
  if (!vn.IsSequence()) c.fail(vn, field + ".vertices", "expected a list of points");
  if (!tn.IsSequence()) c.fail(tn, field + ".triangles", "expected a list of triangles");
  std::vector<Vec3> verts;
  for (std::size_t i = 0; i < vn.size(); ++i) {
    const auto p = vec_field(c, vn[i], field + ".vertices[" + std::to_string(i) + "]", false);
    verts.emplace_back(p[0], p[1], p[2]);
  }
  std::vector<geometry::Tri> tris;
  for (std::size_t i = 0; i < tn.size(); ++i) {
    const std::string f = field + ".triangles[" + std::to_string(i) + "]";
    const YAML::Node idx = tn[i].IsMap() ? require(c, tn[i], "vertex_indices", f) : tn[i];
    const auto v = numbers(c, idx, f + ".vertex_indices");
    if (v.size() != 3) c.fail(idx, f, "a triangle needs 3 vertex indices");
    geometry::Tri t{};
    for (int k = 0; k < 3; ++k) {
      if (v[k] < 0 || v[k] >= static_cast<double>(verts.size()) || v[k] != std::floor(v[k]))
        c.fail(idx, f, "vertex index " + std::to_string(v[k]) + " out of range");
      t[k] = static_cast<std::uint32_t>(v[k]);
    }
    tris.push_back(t);
  }
  if (tris.empty()) c.fail(tn, field + ".triangles", "mesh has no triangles");
  return Shape::triangle_mesh(
      std::make_shared<const geometry::TriangleMesh>(std::move(verts), std::move(tris)));
}

// Shapes of one kind (primitives or meshes) and their poses, composed with the object pose.
void add_shapes(const Ctx& c, const YAML::Node& obj, const std::string& field, const char* list,
                const char* poses, const Pose& object_pose, SceneObject& out) {
  const YAML::Node ln = obj[list];
  if (!ln.IsDefined() || ln.IsNull()) return;
  if (!ln.IsSequence()) c.fail(ln, field + "." + list, "expected a list");
  if (ln.size() == 0) return;
  const YAML::Node pn = require(c, obj, poses, field);
  if (!pn.IsSequence() || pn.size() != ln.size())
    c.fail(pn, field + "." + poses,
           "expected one pose per entry of '" + std::string(list) + "' (" +
               std::to_string(ln.size()) + ")");
  for (std::size_t i = 0; i < ln.size(); ++i) {
    const std::string f = field + "." + list + "[" + std::to_string(i) + "]";
    Shape s = std::string(list) == "primitives" ? primitive(c, ln[i], f) : mesh_msg(c, ln[i], f);
    s.pose =
        object_pose * pose_field(c, pn[i], field + "." + poses + "[" + std::to_string(i) + "]");
    out.shapes.push_back(std::move(s));
  }
}

}  // namespace

Scene parse_planning_scene(std::string_view yaml, std::string_view name) {
  const Ctx c{std::string(name)};
  const YAML::Node root = parse_yaml(yaml, c.file);
  if (!root.IsMap()) c.fail(root, "(root)", "expected a MoveIt PlanningScene map");
  Scene scene;
  const YAML::Node world = root["world"];
  if (!world.IsDefined() || world.IsNull()) return scene;  // a scene without obstacles
  if (!world.IsMap()) c.fail(world, "world", "expected a map with collision_objects");
  const YAML::Node objs = world["collision_objects"];
  if (!objs.IsDefined() || objs.IsNull()) return scene;
  if (!objs.IsSequence()) c.fail(objs, "world.collision_objects", "expected a list");
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const YAML::Node o = objs[i];
    std::string field = "world.collision_objects[" + std::to_string(i) + "]";
    if (!o.IsMap()) c.fail(o, field, "expected a collision object map");
    SceneObject so;
    const YAML::Node id = o["id"];
    if (id.IsDefined() && id.IsScalar()) so.name = id.Scalar();
    if (so.name.empty()) so.name = "object" + std::to_string(i);
    field += " (" + so.name + ")";
    Pose object_pose = Pose::Identity();
    if (o["pose"].IsDefined() && !o["pose"].IsNull())
      object_pose = pose_field(c, o["pose"], field + ".pose");
    for (const char* unsupported : {"planes"}) {
      const YAML::Node u = o[unsupported];
      if (u.IsDefined() && u.IsSequence() && u.size() > 0)
        c.fail(u, field + "." + unsupported, "planes are not supported; use a thin box");
    }
    add_shapes(c, o, field, "primitives", "primitive_poses", object_pose, so);
    add_shapes(c, o, field, "meshes", "mesh_poses", object_pose, so);
    for (std::size_t k = 0; k < so.shapes.size(); ++k)
      validate(so.shapes[k], c.file + ": " + field + " shape " + std::to_string(k));
    scene.objects.push_back(std::move(so));
  }
  return scene;
}

Scene load_planning_scene(const std::filesystem::path& path) {
  return parse_planning_scene(read_file(path), path.string());
}

namespace {

/// goal_constraints entries of position + orientation constraints → r.pose_goals.
void parse_pose_goals(const Ctx& c, const YAML::Node& goals, const robot::RobotModel& model,
                      MotionPlanRequest& r) {
  const std::string root_name = model.links[model.root_link].name;
  for (std::size_t g = 0; g < goals.size(); ++g) {
    const std::string f = "goal_constraints[" + std::to_string(g) + "]";
    const YAML::Node pc = require(c, goals[g], "position_constraints", f);
    const YAML::Node oc = require(c, goals[g], "orientation_constraints", f);
    if (!pc.IsSequence() || pc.size() != 1)
      c.fail(pc, f + ".position_constraints", "expected a list of one constraint");
    if (!oc.IsSequence() || oc.size() != 1)
      c.fail(oc, f + ".orientation_constraints", "expected a list of one constraint");
    auto link_of = [&](const YAML::Node& n, const std::string& where) {
      const YAML::Node ln = require(c, n, "link_name", where);
      if (!ln.IsScalar()) c.fail(ln, where + ".link_name", "expected a link name");
      const int l = model.find_link(ln.Scalar());
      if (l < 0) c.fail(ln, where + ".link_name", "'" + ln.Scalar() + "' is not a link of robot '" + model.name + "'");
      const YAML::Node h = n["header"];
      if (h.IsDefined() && h.IsMap() && h["frame_id"].IsDefined() && h["frame_id"].IsScalar() &&
          !h["frame_id"].Scalar().empty() && h["frame_id"].Scalar() != root_name)
        c.fail(h["frame_id"], where + ".header.frame_id",
               "'" + h["frame_id"].Scalar() + "': give poses in the robot's root frame '" +
                   root_name + "'");
      return l;
    };
    const std::string pf = f + ".position_constraints[0]", of = f + ".orientation_constraints[0]";
    const int l = link_of(pc[0], pf);
    if (link_of(oc[0], of) != l)
      c.fail(oc[0], of + ".link_name", "names another link than the position constraint");
    if (r.pose_link >= 0 && l != r.pose_link)
      c.fail(pc[0], pf + ".link_name", "every pose goal must constrain the same link");
    r.pose_link = l;
    if (pc[0]["target_point_offset"].IsDefined()) {
      const auto o = vec_field(c, pc[0]["target_point_offset"], pf + ".target_point_offset", false);
      r.pose_offset = Vec3(o[0], o[1], o[2]);
    }
    const YAML::Node region = require(c, pc[0], "constraint_region", pf);
    const YAML::Node poses = require(c, region, "primitive_poses", pf + ".constraint_region");
    if (!poses.IsSequence() || poses.size() == 0)
      c.fail(poses, pf + ".constraint_region.primitive_poses", "expected a list of poses");
    const std::string pp = pf + ".constraint_region.primitive_poses[0]";
    const auto p = vec_field(c, require(c, poses[0], "position", pp), pp + ".position", false);
    const auto q = vec_field(c, require(c, oc[0], "orientation", of), of + ".orientation", true);
    Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    if (!(quat.norm() > 1e-9))
      c.fail(oc[0]["orientation"], of + ".orientation", "zero quaternion; use [0, 0, 0, 1] for none");
    Pose T = Pose::Identity();
    T.linear() = quat.normalized().toRotationMatrix();
    T.translation() = Vec3(p[0], p[1], p[2]);
    r.pose_goals.push_back(T);
  }
}

/// path_constraints.orientation_constraints → r.path_*.
void parse_path_constraints(const Ctx& c, const YAML::Node& root, const robot::RobotModel& model,
                            MotionPlanRequest& r) {
  const YAML::Node pc = root["path_constraints"];
  if (!pc.IsDefined() || pc.IsNull()) return;
  if (!pc.IsMap()) c.fail(pc, "path_constraints", "expected a map");
  for (const char* other : {"position_constraints", "joint_constraints", "visibility_constraints"}) {
    const YAML::Node n = pc[other];
    if (n.IsDefined() && n.IsSequence() && n.size() > 0)
      c.fail(n, std::string("path_constraints.") + other,
             "not supported (only orientation_constraints); drop it");
  }
  const YAML::Node oc = pc["orientation_constraints"];
  if (!oc.IsDefined() || oc.IsNull() || (oc.IsSequence() && oc.size() == 0)) return;
  if (!oc.IsSequence() || oc.size() != 1)
    c.fail(oc, "path_constraints.orientation_constraints", "expected a list of one constraint");
  const std::string f = "path_constraints.orientation_constraints[0]";
  const YAML::Node ln = require(c, oc[0], "link_name", f);
  if (!ln.IsScalar()) c.fail(ln, f + ".link_name", "expected a link name");
  r.path_link = model.find_link(ln.Scalar());
  if (r.path_link < 0)
    c.fail(ln, f + ".link_name", "'" + ln.Scalar() + "' is not a link of robot '" + model.name + "'");
  const YAML::Node h = oc[0]["header"];
  const std::string root_name = model.links[model.root_link].name;
  if (h.IsDefined() && h.IsMap() && h["frame_id"].IsDefined() && h["frame_id"].IsScalar() &&
      !h["frame_id"].Scalar().empty() && h["frame_id"].Scalar() != root_name)
    c.fail(h["frame_id"], f + ".header.frame_id",
           "'" + h["frame_id"].Scalar() + "': give the orientation in the robot's root frame '" + root_name + "'");
  const auto q = vec_field(c, require(c, oc[0], "orientation", f), f + ".orientation", true);
  Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (!(quat.norm() > 1e-9)) c.fail(oc[0]["orientation"], f + ".orientation", "zero quaternion");
  r.path_orientation.linear() = quat.normalized().toRotationMatrix();
  const char* keys[] = {"absolute_x_axis_tolerance", "absolute_y_axis_tolerance",
                        "absolute_z_axis_tolerance"};
  for (int k = 0; k < 3; ++k) {
    const double v = number(c, require(c, oc[0], keys[k], f), f + "." + keys[k]);
    if (v < 0) c.fail(oc[0][keys[k]], f + "." + keys[k], "a tolerance is >= 0 (rad)");
    r.path_tolerance[k] = v;
  }
}

}  // namespace

MotionPlanRequest parse_motion_plan_request(std::string_view yaml, std::string_view name,
                                            const robot::RobotModel& model, RequestGoal goal) {
  const Ctx c{std::string(name)};
  const YAML::Node root = parse_yaml(yaml, c.file);
  if (!root.IsMap()) c.fail(root, "(root)", "expected a MoveIt MotionPlanRequest map");
  MotionPlanRequest r;
  // (yaml-cpp: a missing key gives an invalid node; test IsDefined() before anything else.)
  if (root["group_name"].IsDefined() && root["group_name"].IsScalar())
    r.group_name = root["group_name"].Scalar();
  if (root["planner_id"].IsDefined() && root["planner_id"].IsScalar())
    r.planner_id = root["planner_id"].Scalar();
  if (root["allowed_planning_time"].IsDefined())
    r.allowed_planning_time = number(c, root["allowed_planning_time"], "allowed_planning_time");

  // Joint name → q index; -2 for a joint of the model that does not move.
  auto q_index = [&](const YAML::Node& at, const std::string& field, const std::string& joint) {
    const int j = model.find_joint(joint);
    if (j < 0)
      c.fail(at, field,
             "joint '" + joint + "' is not in robot '" + model.name +
                 "' (is this request for another robot?)");
    return model.joints[j].q_index >= 0 ? model.joints[j].q_index : -2;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();

  const YAML::Node js =
      require(c, require(c, root, "start_state", "(root)"), "joint_state", "start_state");
  const YAML::Node names = require(c, js, "name", "start_state.joint_state");
  const YAML::Node pos = require(c, js, "position", "start_state.joint_state");
  if (!names.IsSequence())
    c.fail(names, "start_state.joint_state.name", "expected a list of names");
  const auto p = numbers(c, pos, "start_state.joint_state.position");
  if (p.size() != names.size())
    c.fail(pos, "start_state.joint_state.position",
           std::to_string(p.size()) + " positions for " + std::to_string(names.size()) + " names");
  r.start.assign(model.dof(), nan);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string f = "start_state.joint_state.name[" + std::to_string(i) + "]";
    if (!names[i].IsScalar()) c.fail(names[i], f, "expected a joint name");
    const int qi = q_index(names[i], f, names[i].Scalar());
    if (qi >= 0) r.start[qi] = p[i];
  }
  for (int i = 0; i < model.dof(); ++i)
    if (std::isnan(r.start[i]))
      c.fail(names, "start_state.joint_state.name",
             "joint '" + model.joints[model.q_joints[i]].name + "' has no start position");

  parse_path_constraints(c, root, model, r);
  if (goal == RequestGoal::kOptional &&
      (!root["goal_constraints"].IsDefined() || root["goal_constraints"].IsNull()))
    return r;
  const YAML::Node goals = require(c, root, "goal_constraints", "(root)");
  if (!goals.IsSequence() || goals.size() == 0)
    c.fail(goals, "goal_constraints", "expected a non-empty list of constraints");
  if (goals[0].IsMap() && !goals[0]["joint_constraints"].IsDefined() &&
      goals[0]["position_constraints"].IsDefined()) {
    parse_pose_goals(c, goals, model, r);
    return r;
  }
  const YAML::Node jc = require(c, goals[0], "joint_constraints", "goal_constraints[0]");
  if (!jc.IsSequence()) c.fail(jc, "goal_constraints[0].joint_constraints", "expected a list");
  r.goal.assign(model.dof(), nan);
  for (std::size_t i = 0; i < jc.size(); ++i) {
    const std::string f = "goal_constraints[0].joint_constraints[" + std::to_string(i) + "]";
    const YAML::Node jn = require(c, jc[i], "joint_name", f);
    if (!jn.IsScalar()) c.fail(jn, f + ".joint_name", "expected a joint name");
    const double v = number(c, require(c, jc[i], "position", f), f + ".position");
    const int qi = q_index(jn, f + ".joint_name", jn.Scalar());
    if (qi >= 0) r.goal[qi] = v;
  }
  // MoveIt's joint constraints bind the joints they name; the others keep their start values.
  for (int i = 0; i < model.dof(); ++i) {
    if (std::isnan(r.goal[i]))
      r.goal[i] = r.start[i];
    else
      r.goal_joints.push_back(i);
  }
  if (r.goal_joints.empty())
    c.fail(jc, "goal_constraints[0].joint_constraints",
           "names no moving joint of robot '" + model.name + "'");
  return r;
}

MotionPlanRequest load_motion_plan_request(const std::filesystem::path& path,
                                           const robot::RobotModel& model, RequestGoal goal) {
  return parse_motion_plan_request(read_file(path), path.string(), model, goal);
}

}  // namespace pickplan::collision
