#include "pickplan/sim/detail/sim_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>

#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"

namespace pickplan::sim::detail {
namespace {

void route_mujoco_warnings() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = [](const char* msg) { log::debug(std::string("MuJoCo: ") + msg); };
  });
}

}  // namespace

Pose pose_from(const mjtNum* pos, const mjtNum* mat) {
  Pose p = Pose::Identity();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = mat[3 * r + c];
  p.linear() = R;
  p.translation() = Vec3(pos[0], pos[1], pos[2]);
  return p;
}

void write_pose(const Pose& p, mjtNum* pos, mjtNum* quat) {
  const Eigen::Quaterniond q(p.linear());
  for (int k = 0; k < 3; ++k) pos[k] = p.translation()[k];
  quat[0] = q.w();
  quat[1] = q.x();
  quat[2] = q.y();
  quat[3] = q.z();
}


SimCore::SimCore(const hand::HandModel& h, const SimObject& object,
                 const std::vector<Fixture>& fixtures, const SimSettings& settings,
                 const ArmMount* arm) {
  if (!(settings.timestep > 0) || settings.timestep > 0.002) {
    throw InputError(
        "simulation: timestep must be in (0, 0.002] s (contacts use a 4 ms time constant, "
        "which needs at most half of it per step)");
  }
  hand = h;
  s = settings;
  decomposition = geometry::convex_decomposition(object.mesh, object.decomposition);
  mass = geometry::compute_mass_properties(object.mesh, object.density);
  if (object.mass > 0) {
    mass = geometry::compute_mass_properties(object.mesh, object.mass / mass.volume);
  }
  if (!(mass.mass > 0)) {
    throw InputError("simulation: object '" + object.name + "' has no positive mass");
  }
  actuators = hand_actuators(hand, settings.default_effort);
  const ObjectBody body{&decomposition, mass};
  xml = hand_object_mjcf(hand, body, fixtures, settings, arm);
  compile();
  if (arm != nullptr) {
    const auto& A = *arm->arm;
    arm_qpos.assign(A.joints.size(), -1);
    arm_dof.assign(A.joints.size(), -1);
    arm_actuator.assign(A.joints.size(), -1);
    for (std::size_t j = 0; j < A.joints.size(); ++j) {
      const int id = mj_name2id(m, mjOBJ_JOINT, ("aj" + std::to_string(j)).c_str());
      if (id < 0) continue;
      arm_qpos[j] = m->jnt_qposadr[id];
      arm_dof[j] = m->jnt_dofadr[id];
      arm_actuator[j] = mj_name2id(m, mjOBJ_ACTUATOR, ("aa" + std::to_string(j)).c_str());
    }
  }
}

SimCore::~SimCore() {
if (d) mj_deleteData(d);
if (m) mj_deleteModel(m);
}

void SimCore::compile() {
  route_mujoco_warnings();
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "pickplan_grasp.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw InputError("simulation: MuJoCo could not take the generated model (too large?)");
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
  char error[1024] = "";
  m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    throw InputError(std::string("simulation: MuJoCo rejected the model built for hand '") +
                     hand.name + "': " + error);
  }
  d = mj_makeData(m);
  const auto& K = hand.kinematics;
  root_body = mj_name2id(m, mjOBJ_BODY, ("hl" + std::to_string(K.root_link)).c_str());
  object_body = mj_name2id(m, mjOBJ_BODY, "object");
  const int target = mj_name2id(m, mjOBJ_BODY, "hand_target");
  mocap = target >= 0 ? m->body_mocapid[target] : -1;
  const int free = mj_name2id(m, mjOBJ_JOINT, "hand_free");
  hand_qpos = free >= 0 ? m->jnt_qposadr[free] : -1;
  object_qpos = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "object_free")];
  joint_qpos.assign(K.joints.size(), -1);
  joint_dof.assign(K.joints.size(), -1);
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, ("hj" + std::to_string(j)).c_str());
    if (id < 0) continue;
    joint_qpos[j] = m->jnt_qposadr[id];
    joint_dof[j] = m->jnt_dofadr[id];
  }
  finger_of_body.assign(m->nbody, -1);
  std::vector<std::string> roots;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    const int id = mj_name2id(m, mjOBJ_BODY, ("hl" + std::to_string(l)).c_str());
    const int root = hand::finger_root(K, hand.palm_link, static_cast<int>(l));
    if (id < 0 || root < 0) continue;
    const auto it = std::find(roots.begin(), roots.end(), K.links[root].name);
    finger_of_body[id] = static_cast<int>(it - roots.begin());
    // A compliant pad's own body (mjcf: "hp<link>") belongs to the same finger.
    const int pad = mj_name2id(m, mjOBJ_BODY, ("hp" + std::to_string(l)).c_str());
    if (pad >= 0) finger_of_body[pad] = finger_of_body[id];
    if (it == roots.end()) roots.push_back(K.links[root].name);
  }
  num_fingers = static_cast<int>(roots.size());
  for (const auto& a : actuators) {
    actuator_id.push_back(
        mj_name2id(m, mjOBJ_ACTUATOR, ("ha" + std::to_string(a.joint)).c_str()));
  }
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == object_body) object_geoms_.push_back(g);
  }
}

std::set<int> SimCore::touching() const {
  std::set<int> out;
  for (int i = 0; i < d->ncon; ++i) {
    const int b1 = m->geom_bodyid[d->contact[i].geom1];
    const int b2 = m->geom_bodyid[d->contact[i].geom2];
    const int other = b1 == object_body ? b2 : (b2 == object_body ? b1 : -1);
    if (other >= 0 && finger_of_body[other] >= 0) out.insert(finger_of_body[other]);
  }
  return out;
}

void SimCore::set_gravity(bool on) {
  m->opt.gravity[0] = m->opt.gravity[1] = 0;
  m->opt.gravity[2] = on ? -s.gravity : 0;
}
bool SimCore::unstable() const {
  // A full contact or constraint buffer drops contacts: the result would not be physics.
  return d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_CONTACTFULL].number > 0 ||
         d->warning[mjWARN_CNSTRFULL].number > 0 || !std::isfinite(d->qpos[object_qpos]);
}

void SimCore::place(const Pose& root, std::span<const double> q, const Pose& object) {
  wake_object();
  set_noslip(true);
  mj_resetData(m, d);
  if (hand_qpos >= 0) write_pose(root, d->qpos + hand_qpos, d->qpos + hand_qpos + 3);
  if (mocap >= 0) write_pose(root, d->mocap_pos + 3 * mocap, d->mocap_quat + 4 * mocap);
  write_pose(object, d->qpos + object_qpos, d->qpos + object_qpos + 3);
  const auto& K = hand.kinematics;
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    if (joint_qpos[j] >= 0) d->qpos[joint_qpos[j]] = K.joint_value(static_cast<int>(j), q);
  }
  start_q.assign(actuators.size(), 0.0);
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    const auto& a = actuators[i];
    start_q[i] = K.joint_value(a.joint, q);
    d->ctrl[actuator_id[i]] = a.closing ? start_q[i] : q[a.q_index];
  }
  mj_forward(m, d);
}

bool SimCore::close_fingers(double t) {
  bool all = true;
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    const auto& a = actuators[i];
    if (!a.closing) continue;
    double target = start_q[i] + a.closing_sign * a.speed * t;
    if ((target - a.closed) * a.closing_sign >= 0) {
      target = a.closed;
    } else {
      all = false;
    }
    d->ctrl[actuator_id[i]] = target;
  }
  return all;
}

double SimCore::max_finger_speed() const {
  double v = 0;
  for (const auto& a : actuators) {
    if (a.closing) v = std::max(v, std::abs(d->qvel[joint_dof[a.joint]]));
  }
  return v;
}

SimCore::CloseEnd SimCore::close(const std::function<bool()>& step) {
  const int max_steps = static_cast<int>(s.protocol.max_close_time / s.timestep);
  int still = 0;
  for (int k = 0; k < max_steps && still < 25; ++k) {
    const bool closed = close_fingers((k + 1) * s.timestep);
    if (!step()) return CloseEnd::kStopped;
    if (unstable()) return CloseEnd::kUnstable;
    still = (closed && max_finger_speed() < 1e-3) ? still + 1 : 0;
  }
  return still >= 25 ? CloseEnd::kSettled : CloseEnd::kTimeUp;
}

void SimCore::set_arm(std::span<const double> joint_values, bool also_state) {
  for (std::size_t j = 0; j < arm_qpos.size() && j < joint_values.size(); ++j) {
    if (arm_qpos[j] < 0) continue;
    if (also_state) {
      d->qpos[arm_qpos[j]] = joint_values[j];
      d->qvel[arm_dof[j]] = 0;
    }
    if (arm_actuator[j] >= 0) d->ctrl[arm_actuator[j]] = joint_values[j];
  }
}

bool SimCore::sleep_object() {
  if (asleep_) return true;
  const int dof = m->jnt_dofadr[m->body_jntadr[object_body]];
  const double v = Vec3(d->qvel[dof], d->qvel[dof + 1], d->qvel[dof + 2]).norm();
  const double w = Vec3(d->qvel[dof + 3], d->qvel[dof + 4], d->qvel[dof + 5]).norm();
  if (!(v <= kRestSpeed) || !(w <= kRestTurnRate)) return false;  // still moving: stays awake
  asleep_ = true;
  held_qpos_.assign(d->qpos + object_qpos, d->qpos + object_qpos + 7);
  held_warmstart_.assign(d->qacc_warmstart + dof, d->qacc_warmstart + dof + 6);
  saved_contype_.clear();
  saved_conaffinity_.clear();
  for (const int g : object_geoms_) {
    saved_contype_.push_back(m->geom_contype[g]);
    saved_conaffinity_.push_back(m->geom_conaffinity[g]);
    // Asleep it meets the hand and arm only (their contype), not its support or the fixtures.
    m->geom_contype[g] = 0;
    m->geom_conaffinity[g] = kHandType;
  }
  return true;
}

void SimCore::wake_object() {
  if (!asleep_) return;
  for (std::size_t k = 0; k < object_geoms_.size(); ++k) {
    m->geom_contype[object_geoms_[k]] = saved_contype_[k];
    m->geom_conaffinity[object_geoms_[k]] = saved_conaffinity_[k];
  }
  asleep_ = false;
}

void SimCore::before_step() {
  if (!asleep_) return;
  before_.time = d->time;
  before_.qpos.assign(d->qpos, d->qpos + m->nq);
  before_.qvel.assign(d->qvel, d->qvel + m->nv);
  before_.act.assign(d->act, d->act + m->na);
  before_.warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
}

bool SimCore::after_step() {
  if (!asleep_) return true;
  bool touched = false;
  for (int i = 0; i < d->ncon && !touched; ++i) {
    touched = m->geom_bodyid[d->contact[i].geom1] == object_body ||
              m->geom_bodyid[d->contact[i].geom2] == object_body;
  }
  if (touched) {
    d->time = before_.time;
    std::copy(before_.qpos.begin(), before_.qpos.end(), d->qpos);
    std::copy(before_.qvel.begin(), before_.qvel.end(), d->qvel);
    std::copy(before_.act.begin(), before_.act.end(), d->act);
    std::copy(before_.warmstart.begin(), before_.warmstart.end(), d->qacc_warmstart);
    wake_object();
    return false;
  }
  const int dof = m->jnt_dofadr[m->body_jntadr[object_body]];
  std::copy(held_qpos_.begin(), held_qpos_.end(), d->qpos + object_qpos);
  std::copy(held_warmstart_.begin(), held_warmstart_.end(), d->qacc_warmstart + dof);
  std::fill(d->qvel + dof, d->qvel + dof + 6, 0.0);
  return true;
}

void SimCore::compensate_arm() {
  for (std::size_t j = 0; j < arm_dof.size(); ++j) {
    if (arm_dof[j] >= 0) d->qfrc_applied[arm_dof[j]] = d->qfrc_bias[arm_dof[j]];
  }
}

}  // namespace pickplan::sim::detail
