#pragma once
// The settings of the registered candidate generators (make_generator(name, settings),
// generator.hpp): one struct per generator, every field with its default. A generator records
// its settings as JSON with every grasp (CandidateGenerator::settings_json).
#include <cmath>

#include "pickplan/geometry/medial_axis.hpp"
#include "pickplan/geometry/primitive_fit.hpp"

namespace pickplan::grasp {

/// surface-normal: a random surface point, the approach along its inward normal, a random roll.
struct SurfaceNormalSettings {
  double depth = 0.01;  ///< m: TCP this far past the surface point (then slid back if colliding)
};

/// antipodal: a surface point, a closing direction in its friction cone, the far side along it.
struct AntipodalSettings {
  double cone_fraction = 0.8;       ///< of the friction cone's half angle
  double aperture_fraction = 0.95;  ///< of the hand's max aperture: the widest pair kept
  /// Parallel jaws that do not close fully (hand::closed_aperture > 0, e.g. the youBot
  /// gripper's 16.4 mm): pairs narrower than that are passed over (the fingers stop at their
  /// limits before both touch them), until max_attempts samples in a row find no wider pair;
  /// then the narrower pairs come too (stats: narrow_pairs).
  bool respect_closed_aperture = true;
  int max_attempts = 4096;          ///< samples tried per candidate before the stream ends
};

/// primitives: Miller-style grasp rules per fitted box, cylinder, sphere and cone.
struct PrimitivesSettings {
  /// The decomposition (its min_part_size is set from min_part_aperture_fraction).
  geometry::PrimitiveFitSettings fit;
  double min_part_aperture_fraction = 0.25;  ///< parts thinner than this × max aperture stay whole
  double aperture_fraction = 0.9;  ///< a width across the closing axis up to this × max aperture
  double cone_fraction = 1.0;      ///< antipodal test: this × the friction cone's half angle
  double depth_aperture_fraction = 0.4;  ///< TCP at most this × max aperture past the start point
  int side_angles = 8;                   ///< cylinder and cone sides: approach angles around
  int sphere_directions = 32;            ///< sphere: approach directions (Fibonacci sphere)
  double tilt = 25.0 * M_PI / 180.0;     ///< rad, jitter: approach tilt about the closing axis
  double roll_jitter = 10.0 * M_PI / 180.0;  ///< rad, jitter: roll about the approach
};

/// What both medial planners share: the balls, their filters, the candidate stream over sites
/// and the pre-checks.
struct MedialCommonSettings {
  geometry::MedialBallSettings balls;              ///< open_surface is set from the object
  double min_object_angle = 120.0 * M_PI / 180.0;  ///< rad: balls with a smaller angle are dropped
  double aperture_fraction = 0.9;       ///< balls wider than this × max aperture are dropped
  double min_diameter = 0.0;            ///< m: balls thinner than this (surface detail) are dropped
  int rounds = 64;                      ///< passes over the sites before the stream ends
  double jitter = 30.0 * M_PI / 180.0;  ///< rad: directions turn by up to this after round 0
  bool prechecks = true;                ///< ray pre-checks (off: only the free-approach test)
  double cone_fraction = 0.9;           ///< of the friction cone's half angle, for the pad contacts
  double max_retreat = 0.06;  ///< m: how far the jaw pre-check slides the hand back (parallel)
  /// m: facets within this of a pad's first touch make its predicted patch (0.2 mm: on the
  /// 18 benchmark objects a higher mean FC % than 0.5 mm with franka and robotiq, and on a
  /// 0.3 mm sheet only the touched side).
  double patch_tolerance = 2e-4;
  bool virtual_jaw = true;        ///< articulated hands without a prediction: check as a jaw
  bool skip_repeats = true;       ///< never emit a pose within 1 cm / 15° of an emitted one
  bool revolution_slices = true;  ///< add circular slices about symmetry axes as axis sites
  double width_factor = 2.0;  ///< the chord along the closing axis ≤ this × the ball diameter
  /// Articulated hands: each proposal is pre-checked with the driver's approach and closing
  /// (hand::approach_and_close) and must close to force closure; off: the virtual jaw or the
  /// approach line alone decides.
  bool predict_closing = true;
  double fc_friction_fraction = 1.0;  ///< μ of the predicted contacts, × the hand's
};

/// medial: the balls sliced along the object's principal axes, each slice's centres clustered.
struct MedialSettings {
  MedialCommonSettings common;
  double slice_spacings = 2.0;  ///< slab thickness in sample spacings
  double link_spacings = 2.5;   ///< single-linkage distance in sample spacings
  double compact_spread = 0.5;  ///< a cluster this compact (× ball radius) is an axis
  bool tree_sites = true;       ///< spike tips of the centres' spanning tree
  /// Branching vertices too (off: on the 18 benchmark objects they halve the five-finger
  /// hand's FC % on the cracker box and the mustard bottle and gain nothing elsewhere).
  bool tree_branches = false;
  int tree_min_chain = 4;  ///< balls in a chain before a tip counts as a spike
};

/// medial-grid: a grid over the ball centres, the PCA of each ball's neighbours classifies it.
struct MedialGridSettings {
  MedialCommonSettings common;
  double neighbour_spacings = 3.0;  ///< neighbourhood radius in sample spacings (≥ ball radius)
  double axis_ratio = 0.15;         ///< λ2/λ1 below this: a symmetry axis
  double point_spread = 0.2;        ///< spread below this × radius: a point
  double rim_offset = 0.25;         ///< centroid offset above this × radius: a rim
  bool plane_inside = false;        ///< also sites inside sheets (approach along the normal)
};

}  // namespace pickplan::grasp
