#include "pickplan/sim/detail/mjcf.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/bounding.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/sim/detail/hand_actuators.hpp"

namespace pickplan::sim::detail {
namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

/// Contacts and joint limits near-rigid: MuJoCo's soft constraints sink in by about
/// (1 − d) · (force / effective mass) / (d · stiffness); a 70 N motor on a 13 g finger with the
/// default impedance (d = 0.95, time constant 20 ms) sinks centimetres. Time constant 2 × the
/// timestep and d = 0.99–0.999 keep it under a millimetre.
constexpr const char* kStiff = " solref=\"0.004 1\" solimp=\"0.99 0.999 0.001\"";
/// Reflected drive inertia of an arm joint (kg·m² or kg): keeps the explicit servo stable.
constexpr double kArmArmature = 0.1;
constexpr const char* kStiffLimit = " solreflimit=\"0.004 1\" solimplimit=\"0.99 0.999 0.001\"";

std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

/// MJCF pos and quat (w x y z) attributes of a pose.
std::string pose_attrs(const Pose& p) {
  const Eigen::Quaterniond q(p.linear());
  return "pos=\"" + vec(p.translation()) + "\" quat=\"" + num(q.w()) + " " + num(q.x()) + " " +
         num(q.y()) + " " + num(q.z()) + "\"";
}

std::string vertex_list(const std::vector<Vec3>& v) {
  std::string s;
  for (const auto& p : v) {
    if (!s.empty()) s += ' ';
    s += vec(p);
  }
  return s;
}

class Writer {
 public:
  Writer(const hand::HandModel& hand, const ObjectBody& object,
         const std::vector<Fixture>& fixtures, const SimSettings& s, const ArmMount* arm)
      : hand_(hand), object_(object), fixtures_(fixtures), s_(s), arm_(arm) {
    contact_ = "condim=\"" + std::string(hand.contact == hand::ContactKind::kSoftFinger ? "4" : "3") +
               "\" friction=\"" + num(hand.friction) + " " +
               num(std::max(hand.torsional_friction, 1e-6)) + " 0.0001\"" + kStiff;
    actuators_ = hand_actuators(hand, s.default_effort);
  }

  std::string write() {
    const auto& K = hand_.kinematics;
    std::ostringstream body;
    if (arm_ == nullptr) {
      body << "  <body name=\"hand_target\" mocap=\"true\"/>\n";
      hand_root(body, "  ", nullptr);
    } else {
      const auto& A = *arm_->arm;
      body << "  <body name=\"al" << A.root_link << "\" " << pose_attrs(arm_->base) << ">\n";
      arm_link(A.root_link, body, "    ");
      body << "  </body>\n";
    }
    object_body(body);
    for (std::size_t i = 0; i < fixtures_.size(); ++i) {
      const auto& f = fixtures_[i];
      const std::string friction = " friction=\"" + num(f.friction) + " 0.005 0.0001\"";
      body << "  <geom name=\"fixture" << i << "\" type=\"box\" size=\"" << vec(0.5 * f.size)
           << "\" " << pose_attrs(f.pose) << " contype=\""
           << (f.support ? kSupportType : kFixtureType) << "\" conaffinity=\""
           << (f.support ? kSupportAffinity : kFixtureAffinity) << "\"" << friction << kStiff
           << "/>\n";
      if (f.support) {
        Pose top = f.pose;
        top.translation() = f.pose * Vec3(0, 0, 0.5 * f.size.z());
        body << "  <geom name=\"support" << i << "\" type=\"plane\" size=\"0 0 1\" "
             << pose_attrs(top) << " contype=\"" << kSupportPlaneType << "\" conaffinity=\""
             << kSupportPlaneAffinity << "\"" << friction << kStiff << "/>\n";
      }
    }
    std::ostringstream out;
    out << "<mujoco model=\"pickplan_grasp\">\n"
        << "  <compiler angle=\"radian\" boundmass=\"0.001\" boundinertia=\"1e-7\"/>\n"
        << "  <option timestep=\"" << num(s_.timestep) << "\" gravity=\"0 0 " << num(-s_.gravity)
        << "\" cone=\"elliptic\" impratio=\"" << num(s_.impratio) << "\" noslip_iterations=\""
        << s_.noslip_iterations << "\"/>\n"
        << "  <size nconmax=\"250\" njmax=\"1000\"/>\n"
        << "  <asset>\n"
        << assets_.str() << "  </asset>\n"
        << "  <worldbody>\n"
        << body.str() << "  </worldbody>\n"
        << "  <equality>\n";
    if (arm_ == nullptr) {
      out << "    <weld body1=\"hand_target\" body2=\"hl" << K.root_link
          << "\" solref=\"0.01 1\"/>\n";
    }
    for (std::size_t j = 0; j < K.joints.size(); ++j) {
      const auto& J = K.joints[j];
      if (!J.mimic || J.type == robot::JointType::kFixed) continue;
      out << "    <joint joint1=\"hj" << j << "\" joint2=\"hj" << J.mimic->joint << "\" polycoef=\""
          << num(J.mimic->offset) << " " << num(J.mimic->multiplier) << " 0 0 0\"/>\n";
    }
    out << "  </equality>\n  <actuator>\n";
    for (const auto& a : actuators_) {
      out << "    <general name=\"ha" << a.joint << "\" joint=\"hj" << a.joint
          << "\" gainprm=\"" << num(a.kp) << "\" biastype=\"affine\" biasprm=\"0 " << num(-a.kp)
          << " " << num(-a.kv) << "\" forcelimited=\"true\" forcerange=\"" << num(-a.effort)
          << " " << num(a.effort) << "\"/>\n";
    }
    if (arm_ != nullptr) {
      const auto& A = *arm_->arm;
      for (std::size_t j = 0; j < A.joints.size(); ++j) {
        if (!arm_joint_written_[j]) continue;
        const auto& J = A.joints[j];
        const double effort = J.effort > 0 ? J.effort : 50.0;
        const double kp = effort / 0.05;
        const double kv = std::min(1.4 * std::sqrt(kp * kArmArmature), 0.8 * kArmArmature / 0.002);
        out << "    <general name=\"aa" << j << "\" joint=\"aj" << j << "\" gainprm=\"" << num(kp)
            << "\" biastype=\"affine\" biasprm=\"0 " << num(-kp) << " " << num(-kv)
            << "\" forcelimited=\"true\" forcerange=\"" << num(-effort) << " " << num(effort)
            << "\"/>\n";
      }
    }
    out << "  </actuator>\n</mujoco>\n";
    return out.str();
  }

 private:
  /// The hand's root body: free (welded to the mocap body) or at `mount` in its parent.
  void hand_root(std::ostringstream& out, const std::string& indent, const Pose* mount) {
    const auto& K = hand_.kinematics;
    out << indent << "<body name=\"hl" << K.root_link << "\"";
    if (mount != nullptr) out << " " << pose_attrs(*mount);
    out << ">\n";
    if (mount == nullptr) out << indent << "  <freejoint name=\"hand_free\"/>\n";
    link_geoms(K.root_link, out, indent + "  ");
    for (int j : K.links[K.root_link].child_joints) child_body(j, out, indent + "  ");
    out << indent << "</body>\n";
  }

  /// Arm link `l`'s geoms and children (its body is open); the hand hangs from the flange.
  void arm_link(int l, std::ostringstream& out, const std::string& indent) {
    const auto& A = *arm_->arm;
    arm_joint_written_.resize(A.joints.size(), false);
    geoms(A.links[l], "am" + std::to_string(l), out, indent, Vec3::Zero());
    if (l == arm_->flange_link) {
      hand_root(out, indent, &arm_->flange_to_hand);
      return;
    }
    for (int j : A.links[l].child_joints) {
      const auto& J = A.joints[j];
      out << indent << "<body name=\"al" << J.child_link << "\" " << pose_attrs(J.origin) << ">\n";
      if (J.type != robot::JointType::kFixed) {
        arm_joint_written_[j] = true;
        joint_element(out, indent + "  ", "aj" + std::to_string(j), J, kArmArmature);
      }
      arm_link(J.child_link, out, indent + "  ");
      out << indent << "</body>\n";
    }
  }

  /// A hinge or slide joint with its range (continuous joints unlimited) and near-rigid limits.
  static void joint_element(std::ostringstream& out, const std::string& indent,
                            const std::string& name, const robot::Joint& J, double armature) {
    const bool slide = J.type == robot::JointType::kPrismatic;
    out << indent << "<joint name=\"" << name << "\" type=\"" << (slide ? "slide" : "hinge")
        << "\" axis=\"" << vec(J.axis) << "\" armature=\"" << num(armature) << "\"" << kStiffLimit;
    if (J.has_position_limits && J.type != robot::JointType::kContinuous) {
      out << " limited=\"true\" range=\"" << num(J.lower) << " " << num(J.upper) << "\"";
    }
    out << "/>\n";
  }

  void child_body(int j, std::ostringstream& out, const std::string& indent) {
    const auto& K = hand_.kinematics;
    const auto& J = K.joints[j];
    out << indent << "<body name=\"hl" << J.child_link << "\" " << pose_attrs(J.origin) << ">\n";
    const std::string in = indent + "  ";
    if (J.type != robot::JointType::kFixed) {
      double armature = J.type == robot::JointType::kPrismatic ? 0.1 : 0.001;
      for (const auto& a : actuators_) {
        if (a.joint == j) armature = a.armature;
      }
      joint_element(out, in, "hj" + std::to_string(j), J, armature);
    }
    Vec3 closing_dir = Vec3::Zero();  // link frame
    double effort = 0;
    for (const auto& a : actuators_) {
      if (a.closing && a.joint == j && J.type == robot::JointType::kPrismatic)
        closing_dir = a.closing_sign * J.axis.normalized(), effort = a.effort;
    }
    if (closing_dir.squaredNorm() > 0 && s_.compliant_pads && hand_.pad_compliance > 0) {
      sprung_pad(J.child_link, closing_dir, effort, out, in);
    } else {
      link_geoms(J.child_link, out, in, closing_dir);
    }
    for (int c : K.links[J.child_link].child_joints) child_body(c, out, in);
    out << indent << "</body>\n";
  }

  /// A compliant pad (hand::HandModel::pad_compliance c > 0): the finger link's shapes ride on
  /// a body of their own that slides back along the closing direction by up to c against a
  /// critically damped spring of 1.5 × the finger's rated force / c (the rated force alone
  /// compresses it by 2/3 c; the closing servo's grip in the simulation by about 0.9 c); the
  /// finger's carriage keeps a small mass of its own. Contacts stay as stiff as
  /// every other's: MuJoCo 2.2.2 has no deformable bodies, and soft contacts would let a pad
  /// sink through a thin wall instead of yielding.
  void sprung_pad(int link, const Vec3& closing_dir, double effort, std::ostringstream& out,
                  const std::string& indent) {
    const double c = hand_.pad_compliance;
    const double k = 1.5 * effort / c;
    constexpr double kCarriageMass = 0.01, kPadArmature = 0.005;
    double pad_mass = kPadArmature;
    for (const auto& g : hand_.kinematics.links[link].collision)
      if (g.kind == robot::Geometry::Kind::kBox) pad_mass += 1000 * g.size.prod();
    out << indent << "<inertial pos=\"0 0 0\" mass=\"" << num(kCarriageMass)
        << "\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n";
    out << indent << "<body name=\"hp" << link << "\">\n";
    const std::string in = indent + "  ";
    out << in << "<joint name=\"hp" << link << "\" type=\"slide\" axis=\"" << vec(-closing_dir)
        << "\" limited=\"true\" range=\"0 " << num(c) << "\" stiffness=\"" << num(k)
        << "\" damping=\"" << num(2 * std::sqrt(k * pad_mass)) << "\" armature=\""
        << num(kPadArmature) << "\"" << kStiffLimit << "/>\n";
    link_geoms(link, out, in, closing_dir);
    out << indent << "</body>\n";
  }

  /// Small spheres standing 0.5 mm proud of the face of `box` that faces `closing_dir` (link
  /// frame): a flat pad then touches in many points. MuJoCo 2.2.2 gives one contact per pair of
  /// convex shapes, and a pad resting on one point tilts the object out of the grip.
  void pad_spheres(const robot::Geometry& box, const Vec3& closing_dir, std::ostringstream& out,
                   const std::string& indent) {
    const Eigen::Matrix3d R = box.origin.linear();
    int face = -1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(R.col(k).dot(closing_dir)) > 0.9) face = k;
    }
    if (face < 0) return;
    const double side = R.col(face).dot(closing_dir) > 0 ? 1.0 : -1.0;
    const Vec3 n = side * R.col(face);
    const int ua = (face + 1) % 3, va = (face + 2) % 3;
    constexpr double kRadius = 0.0015, kProud = 0.0005, kSpacing = 0.010;
    const double hu = 0.5 * box.size[ua] - kRadius, hv = 0.5 * box.size[va] - kRadius;
    if (hu <= 0 || hv <= 0) return;
    const int nu = std::max(2, static_cast<int>(std::ceil(2 * hu / kSpacing)) + 1);
    const int nv = std::max(2, static_cast<int>(std::ceil(2 * hv / kSpacing)) + 1);
    const Vec3 centre = box.origin.translation() + n * (0.5 * box.size[face] + kProud - kRadius);
    for (int i = 0; i < nu; ++i) {
      for (int k = 0; k < nv; ++k) {
        const Vec3 p = centre + R.col(ua) * (-hu + 2 * hu * i / (nu - 1)) +
                       R.col(va) * (-hv + 2 * hv * k / (nv - 1));
        out << indent << "<geom type=\"sphere\" size=\"" << num(kRadius) << "\" pos=\"" << vec(p)
            << "\" mass=\"0\" contype=\"" << kHandType << "\" conaffinity=\"" << kHandAffinity
            << "\" " << contact_ << "/>\n";
      }
    }
  }

  void link_geoms(int l, std::ostringstream& out, const std::string& indent,
                  const Vec3& closing_dir = Vec3::Zero()) {
    geoms(hand_.kinematics.links[l], "hm" + std::to_string(l), out, indent, closing_dir);
  }

  /// A link's collision shapes; mesh assets are named `asset` + "_" + the shape's index.
  void geoms(const robot::Link& link, const std::string& asset, std::ostringstream& out,
             const std::string& indent, const Vec3& closing_dir) {
    std::ostringstream pads;
    for (std::size_t k = 0; k < link.collision.size(); ++k) {
      const auto& g = link.collision[k];
      out << indent << "<geom ";
      switch (g.kind) {
        case robot::Geometry::Kind::kBox:
          out << "type=\"box\" size=\"" << vec(0.5 * g.size) << "\"";
          if (closing_dir.squaredNorm() > 0) pad_spheres(g, closing_dir, pads, indent);
          break;
        case robot::Geometry::Kind::kCylinder:
          out << "type=\"cylinder\" size=\"" << num(g.radius) << " " << num(0.5 * g.length) << "\"";
          break;
        case robot::Geometry::Kind::kSphere:
          out << "type=\"sphere\" size=\"" << num(g.radius) << "\"";
          break;
        case robot::Geometry::Kind::kCapsule:
          out << "type=\"capsule\" size=\"" << num(g.radius) << " " << num(0.5 * g.length) << "\"";
          break;
        case robot::Geometry::Kind::kMesh: {
          const std::string name = asset + "_" + std::to_string(k);
          geometry::MeshLoadSettings ls;
          ls.unit = geometry::LengthUnit::kMetre;  // URDF meshes are in metres
          const auto loaded = geometry::load_mesh(g.mesh, ls);
          std::vector<Vec3> v = loaded.mesh.vertices();
          for (auto& p : v) p = p.cwiseProduct(g.scale);
          const auto hull = geometry::convex_hull(v);
          assets_ << "    <mesh name=\"" << name << "\" vertex=\"" << vertex_list(hull.vertices())
                  << "\"/>\n";
          out << "type=\"mesh\" mesh=\"" << name << "\"";
          break;
        }
      }
      out << " " << pose_attrs(g.origin) << " contype=\"" << kHandType << "\" conaffinity=\""
          << kHandAffinity << "\" " << contact_ << "/>\n";
    }
    out << pads.str();
  }

  void object_body(std::ostringstream& out) {
    const auto& m = object_.mass;
    const auto& I = m.inertia;
    out << "  <body name=\"object\">\n    <freejoint name=\"object_free\"/>\n"
        << "    <inertial pos=\"" << vec(m.center_of_mass) << "\" mass=\"" << num(m.mass)
        << "\" fullinertia=\"" << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " "
        << num(I(0, 1)) << " " << num(I(0, 2)) << " " << num(I(1, 2)) << "\"/>\n";
    const auto& pieces = object_.pieces->pieces;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      assets_ << "    <mesh name=\"obj" << i << "\" vertex=\"" << vertex_list(pieces[i].vertices())
              << "\"/>\n";
      out << "    <geom name=\"object" << i << "\" type=\"mesh\" mesh=\"obj" << i
          << "\" contype=\"" << kObjectType << "\" conaffinity=\"" << kObjectAffinity << "\" "
          << contact_ << "/>\n";
    }
    out << "  </body>\n";
  }

  const hand::HandModel& hand_;
  const ObjectBody& object_;
  const std::vector<Fixture>& fixtures_;
  SimSettings s_;
  std::string contact_;
  std::vector<HandActuator> actuators_;
  std::ostringstream assets_;
  const ArmMount* arm_ = nullptr;
  std::vector<bool> arm_joint_written_;
};

}  // namespace

std::string hand_object_mjcf(const hand::HandModel& hand, const ObjectBody& object,
                             const std::vector<Fixture>& fixtures, const SimSettings& s,
                             const ArmMount* arm) {
  if (object.pieces == nullptr || object.pieces->pieces.empty()) {
    throw InputError("simulation: the object has no convex pieces to collide with");
  }
  if (arm != nullptr && (arm->arm == nullptr || arm->flange_link < 0)) {
    throw InputError("simulation: an arm mount needs the arm and its flange link");
  }
  return Writer(hand, object, fixtures, s, arm).write();
}

}  // namespace pickplan::sim::detail
