#pragma once
// Physics verification of a grasp with MuJoCo: a free-floating hand (no arm) closes on a free
// object and carries it through the lift-and-shake protocol below; the grasp holds when the
// object stays in the hand. MuJoCo stays inside sim/ (this header does not include it).
//
// Model (generated as MJCF in memory, docs/simulation.md):
// - the hand's links are bodies with their URDF collision shapes (boxes, cylinders, spheres,
//   capsules; meshes as their convex hulls); its root carries a free joint welded to a mocap
//   body that follows the protocol's motion; mimic joints are equality constraints;
// - every closing joint (and each mimic follower of one) is driven by a force-limited position
//   servo, as gripper drives are: its target runs to the closed limit at the joint's rated
//   speed (URDF velocity) and the servo saturates at the joint's URDF effort (the rated grip
//   force: 70 N per Franka finger) once the finger rests on the object; other joints hold the
//   preshape; a box pad facing the closing direction carries a grid of small spheres 0.5 mm
//   proud of it, so a flat pad touches in many points (MuJoCo 2.2.2 makes one contact per pair
//   of convex shapes);
// - the object is one body with a free joint, its mass and inertia from the mesh (exact, not
//   from the hulls) and its collision shape a convex decomposition
//   (geometry/convex_decomposition.hpp);
// - contacts: elliptic friction cones with the hand file's μ, condim 4 (torsional friction γ)
//   for soft-finger hands, impratio 10 and noslip iterations, which together stop the slow
//   creep of soft contacts under a steady load; near-rigid impedance (time constant 4 ms,
//   d = 0.99–0.999) so a 70 N grip sinks in well under a millimetre.
//
// Protocol (ShakeProtocol): gravity off while the fingers close (the object floats where it is
// until gripped); gravity on along the object frame's −z; lift 10 cm in 0.5 s (minimum-jerk),
// hold 0.5 s; shake ±2 cm at 2 Hz along x, then y, then z (1 s each); turn ±15° about the
// approach axis at 2 Hz (1 s); hold 0.5 s. Holds when, at every step after closing, the
// object's centre of mass stays within 2 cm of where it was in the hand and its orientation
// within 20°, and at the end the fingers that gripped (at least two) still touch it.
// The simulation is deterministic: the same inputs give the same verdict and numbers.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/convex_decomposition.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::sim {

using robot::Pose;
using robot::Vec3;

struct SimObject {
  std::string name = "object";
  geometry::TriangleMesh mesh;  ///< object frame, metres; closed and outward wound
  double mass = 0;              ///< kg; ≤ 0: density × the mesh's volume
  double density = 1000;        ///< kg/m³, used when mass ≤ 0
  geometry::ConvexDecompositionSettings decomposition;
};

/// A static box (printer bed, table) in the object frame.
struct Fixture {
  std::string name = "fixture";
  Pose pose = Pose::Identity();
  Vec3 size = Vec3::Zero();  ///< edge lengths, m
  double friction = 0.5;
  /// A support (table, printer bed): the object rests on the plane of its top face (+z of its
  /// frame), unbounded, and does not collide with the box itself; the hand and arm collide with
  /// the box. A plane touches a convex piece in several points, a box in one, on which a
  /// resting object rocks.
  bool support = false;
};

struct ShakeProtocol {
  double max_close_time = 1.0;  ///< s the fingers may take to settle on the object
  double lift_height = 0.10;    ///< m
  double lift_time = 0.5;       ///< s
  double hold_time = 0.5;       ///< s after the lift
  double shake_amplitude = 0.02;  ///< m
  double shake_frequency = 2.0;   ///< Hz
  double shake_time = 1.0;        ///< s per axis (x, y, z)
  double twist_amplitude = 15.0 * M_PI / 180.0;  ///< rad about the approach axis
  double twist_time = 1.0;                       ///< s
  double final_hold_time = 0.5;                  ///< s
};

struct SimSettings {
  double timestep = 0.002;  ///< s; at most 0.002 (the contact time constant is 4 ms)
  double impratio = 10;
  int noslip_iterations = 10;
  double gravity = 9.81;  ///< m/s² along the object frame's −z
  ShakeProtocol protocol;
  double max_translation = 0.02;              ///< m the centre of mass may move in the hand
  double max_rotation = 20.0 * M_PI / 180.0;  ///< rad the object may turn in the hand
  /// N (or N·m) each closing joint pushes with when its URDF gives no effort.
  double default_effort = 20;
  double budget_s = 10;  ///< wall-clock budget of one simulate() call; non-positive: unlimited
  /// Hands with compliant pads (hand::HandModel::pad_compliance > 0, the soft gripper): each
  /// closing finger's pad rides on a sprung slide that yields up to the compliance under the
  /// grip (docs/simulation.md). false: the pads are as rigid as every other finger. Off by
  /// default: the extra joints make the FDM picks' simulations slower.
  bool compliant_pads = false;
  /// Picks (PickSimulator): the settled part sleeps through the approach until the hand or arm
  /// touches it (SimCore::sleep_object; docs/simulation.md#picks). false: simulated throughout.
  bool sleep_resting_object = true;
};

struct GraspSimResult {
  bool holds = false;
  bool timed_out = false;  ///< the budget ran out (holds is false)
  /// Where it failed: "close", "lift", "hold", "shake_x", "shake_y", "shake_z", "twist",
  /// "final_hold" (empty when it holds).
  std::string failed_phase;
  std::string reason;  ///< one line for people (empty when it holds)
  int fingers_gripping = 0;  ///< fingers touching the object after closing
  int fingers_at_end = 0;    ///< of those, still touching at the end
  double max_translation = 0;  ///< m, largest centre-of-mass motion in the hand after closing
  double max_rotation = 0;     ///< rad, largest turn in the hand after closing
  std::vector<double> closed_q;  ///< hand joint values after closing (size hand dof)
  double sim_time_s = 0;         ///< simulated seconds
  int steps = 0;
  /// Most contacts and constraint rows at once (MuJoCo's buffers hold 250 and 1,000: a
  /// simulation that fills one is reported unstable).
  int max_contacts = 0, max_constraints = 0;
  double time_s = 0;  ///< wall time
};

/// One hand and one object compiled into a MuJoCo model once; simulate() runs a grasp on a
/// fresh copy of the state each time (so grasps of the same pair reuse the model).
class GraspSimulator {
 public:
  /// Throws InputError for an object that is not a closed solid, a hand geometry MuJoCo cannot
  /// take, or a model MuJoCo rejects (its message included).
  GraspSimulator(const hand::HandModel& hand, const SimObject& object,
                 std::vector<Fixture> fixtures = {}, const SimSettings& settings = {});
  ~GraspSimulator();
  GraspSimulator(const GraspSimulator&) = delete;
  GraspSimulator& operator=(const GraspSimulator&) = delete;

  /// Places the hand's TCP at `tcp_in_object` opened to `preshape_q` (size hand dof), closes
  /// it and runs the protocol within the settings' budget_s, or within `deadline` when it is
  /// limited (a caller's budget across several grasps). Throws InputError for a wrong-sized
  /// preshape.
  GraspSimResult simulate(const Pose& tcp_in_object, std::span<const double> preshape_q,
                          const Deadline& deadline = Deadline());

  /// Lets the object rest for `seconds` with gravity on and the hand away: how far (m) its
  /// centre of mass moved. For checking that an object on a fixture stays put.
  double rest_drift(double seconds, const Pose& object_pose = Pose::Identity());

  const geometry::ConvexDecomposition& decomposition() const;
  double object_mass() const;
  const std::string& mjcf() const;  ///< the generated model text

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickplan::sim
