#pragma once
// Closing simulation: place the hand, open it to a preshape, close the fingers to contact.
//
// Two exact contact searches, picked per hand:
// - Parallel jaws (closing joints prismatic, moving box-shaped pads along a pad face's
//   normal): the pad's leading face swept along its motion is a prism; each object triangle
//   near it is clipped to the prism and the smallest travel over the clipped polygons'
//   vertices is the first contact — no stepping. Each finger stops at its own contact (the
//   object is assumed to centre itself between the jaws). Points within `patch_tolerance` (or
//   the hand's pad compliance, for soft pads) of the pad's plane at that moment form a patch
//   (the 2-D hull of the touching region, point contacts) if they span an area; a line of at
//   least `min_line_length` (a pad along a cylinder) gives soft-finger contacts at its two
//   ends; else the touch is a single soft-finger contact (normals averaged over the facets).
// - Articulated fingers (revolute or prismatic closing joints, capsule links): conservative
//   advancement. Every closing joint moves at its rate (direction × ratio); the exact
//   capsule–mesh distance d of each moving link and a bound V on its speed (Σ |joint rate| ×
//   the largest distance of the link from that joint's axis, from the URDF) give a motion that
//   is certainly free: d / V. Links advance to within `contact_tolerance` of the surface (never
//   into it). When a link touches, the joints that move it stop; the other joints of the same
//   finger keep closing (coupled distal links wrap around, as GraspIt's auto-grasp); joints also
//   stop at their limits.
// approach_and_close adds the approach: the opened hand moves along the TCP's z axis until a
// link touches (boxes: exact prism sweep; capsules: conservative advancement), then closes;
// with too few fingers touching it backs off (power) or steps forward (precision) and retries.
#include <memory>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::hand {

struct ClosingSettings {
  std::string preshape = "open";
  /// m: points of the object this close to the pad's plane at first contact form its patch
  /// (flat-on-flat); a curved surface touches in one point → one soft-finger contact.
  double patch_tolerance = 1e-6;
  double min_patch_area = 1e-6;  ///< m² (1 mm²): smaller touching regions count as a point
  int max_patch_points = 8;      ///< contact points kept per patch (hull vertices)
  /// m: a touching region that is a line at least this long (a pad along a cylinder) gives two
  /// soft contacts at its ends; shorter ones give one.
  double min_line_length = 5e-3;
  /// m: articulated links stop when this close to the surface (never closer than half of it).
  double contact_tolerance = 5e-5;
  int max_steps = 2000;  ///< bound on conservative-advancement steps per closing
  /// Parallel jaws: take flat faces (the BVH's planar patches) under a pad whole instead of
  /// triangle by triangle. The same touches, travels and patch hulls; off only to cross-check.
  bool use_planar_patches = true;
};

struct ApproachSettings {
  double max_distance = 0.3;   ///< m of travel along the approach axis before giving up
  double retreat_step = 0.01;  ///< m: power grasps back off this much and retry when < 2 touch
  double precision_standoff = 0.01;  ///< m: precision grasps close this far before contact
  double precision_step = 0.004;     ///< m: and step forward this much while fingers miss
  int max_retries = 3;
};

struct HandContact {
  Vec3 point = Vec3::Zero();    ///< on the object surface, object frame
  Vec3 normal = Vec3::UnitZ();  ///< object surface normal pointing INTO the object
  int link = -1;                ///< hand link index
  int finger = -1;  ///< index of the finger in finger_names; -1 for the palm (or other fixed link)
  bool soft = false;  ///< single touch of a pad: soft-finger contact
};

struct ClosingResult {
  /// kNoResult: fewer than two fingers touched (approach_and_close: one finger suffices when
  /// the hand rests on its palm)
  Status status = Status::kOk;
  std::vector<HandContact> contacts;
  std::vector<double> q;              ///< final joint values (the smallest travel among fingers
                                      ///< driven by one joint sets it; see finger_travel)
  std::vector<double> finger_travel;  ///< m each finger moved until contact (or its limit)
  std::vector<bool> finger_touched;
  std::vector<std::string> finger_names;  ///< per finger: the link where its chain leaves the palm
  bool collision = false;                 ///< the opened hand already intersects the object
  std::string collision_link;             ///< the first link found in collision
  Pose tcp = Pose::Identity();            ///< TCP pose in the object frame where the hand closed
  double approach_travel = 0;             ///< m moved along the approach axis (approach_and_close)
  int retries = 0;  ///< back-off / step-forward retries used (approach_and_close)
  int steps = 0;    ///< conservative-advancement steps (articulated hands)
  double time_s = 0;
};

/// Whether the hand opened to `preshape` with its TCP at `tcp_in_object` already intersects
/// `object`: close_hand's ClosingResult::collision, without the closing. Throws InputError for
/// an unknown preshape.
bool opened_hand_collides(const HandModel& hand, const geometry::TriangleMesh& object,
                          const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                          const std::string& preshape);

/// The hand opened to one preshape, placed at many poses (a planner's retreat steps): its
/// forward kinematics done once, each test allocation-free. collides() answers as
/// opened_hand_collides, close() as close_hand with this preshape. Not thread-safe.
class OpenedHand {
 public:
  /// Throws InputError for an unknown preshape.
  OpenedHand(const HandModel& hand, const std::string& preshape);
  ~OpenedHand();
  OpenedHand(OpenedHand&&) noexcept;
  OpenedHand& operator=(OpenedHand&&) noexcept;
  const std::string& preshape() const;
  bool collides(const geometry::TriangleMesh& object, const geometry::MeshBvh& bvh,
                const Pose& tcp_in_object);
  /// close_hand at `tcp_in_object` with `settings` (whose preshape is ignored: this one).
  ClosingResult close(const geometry::TriangleMesh& object, const geometry::MeshBvh& bvh,
                      const Pose& tcp_in_object, const ClosingSettings& settings);

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Closes `hand` with its TCP at `tcp_in_object` (object frame) on `object` (with its
/// `bvh`). Throws InputError for an unknown preshape or a hand it cannot simulate.
ClosingResult close_hand(const HandModel& hand, const geometry::TriangleMesh& object,
                         const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                         const ClosingSettings& settings = {});

/// Opens the hand to the preshape at `start_tcp` (object frame), moves it along the TCP's z
/// axis until the first link touches the object (or `max_distance`), then closes it: power
/// preshapes at contact, precision preshapes `precision_standoff` before it. With fewer than two
/// fingers touching (or, resting on the palm, none), power grasps back off by `retreat_step` and
/// precision grasps step forward by `precision_step` (at most `max_retries` times). A hand that
/// starts in collision is returned with collision = true and not moved; one that touches nothing
/// within max_distance returns status kNoResult.
ClosingResult approach_and_close(const HandModel& hand, const geometry::TriangleMesh& object,
                                 const geometry::MeshBvh& bvh, const Pose& start_tcp,
                                 const ClosingSettings& settings = {},
                                 const ApproachSettings& approach = {});

}  // namespace pickplan::hand
