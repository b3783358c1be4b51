#pragma once
// Closing simulation: place the hand, open it to a preshape, close the fingers to contact.
//
// Implemented for parallel jaws: closing joints (and the joints mimicking them) that are
// prismatic and move box-shaped finger pads along a pad face's normal. Contact is exact:
// the pad's leading face swept along its motion is a prism; each object triangle near it is
// clipped to the prism and the smallest travel over the clipped polygons' vertices is the
// first contact — no stepping. Each finger stops at its own contact (the object is assumed
// to centre itself between the jaws). Points within `patch_tolerance` of the pad's plane at
// that moment form a patch (the 2-D hull of the touching region, point contacts) if they span an
// area; else the touch is a single soft-finger contact. Other hands (revolute fingers) are not
// simulated yet: close_hand throws InputError for them.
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
};

struct HandContact {
  Vec3 point = Vec3::Zero();    ///< on the object surface, object frame
  Vec3 normal = Vec3::UnitZ();  ///< object surface normal pointing INTO the object
  int link = -1;                ///< hand link index
  int finger = -1;              ///< index of the finger (moving link) in closing order
  bool soft = false;            ///< single touch of a pad: soft-finger contact
};

struct ClosingResult {
  Status status = Status::kOk;  ///< kNoResult: fewer than two fingers touched
  std::vector<HandContact> contacts;
  std::vector<double> q;              ///< final joint values (the smallest travel among fingers
                                      ///< driven by one joint sets it; see finger_travel)
  std::vector<double> finger_travel;  ///< m each finger moved until contact (or its limit)
  std::vector<bool> finger_touched;
  bool collision = false;      ///< the opened hand already intersects the object
  std::string collision_link;  ///< the first link found in collision
  double time_s = 0;
};

/// Closes `hand` with its TCP at `tcp_in_object` (object frame) on `object` (with its
/// `bvh`). Throws InputError for an unknown preshape or a hand it cannot simulate.
ClosingResult close_hand(const HandModel& hand, const geometry::TriangleMesh& object,
                         const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                         const ClosingSettings& settings = {});

}  // namespace pickplan::hand
