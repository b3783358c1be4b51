#pragma once
// Sphere models of robot links: read from a "spherized" URDF (every collision geometry a
// <sphere>), or generated from the link's collision geometry with a guaranteed
// conservative cover (see cover_shape).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "pickplan/collision/checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/collision/scene.hpp"

namespace pickplan::collision {

struct Sphere {
  Vec3 center = Vec3::Zero();  ///< in the link (or owner) frame
  double radius = 0;
};

/// A joint-space table for one pair of links whose relative pose depends on at most three
/// joint values (e.g. the Panda's link5 and hand: joints 6 and 7): a grid over those values
/// in which a set bit certifies that, for every configuration inside that cell, the two
/// links' sphere covers keep apart — so the links cannot touch, if the covers are conservative.
/// Built by certifying cells with a Lipschitz bound (cover distance at the cell centre minus
/// the most the links can move within the cell), refining cells near contact.
struct PairTable {
  int link_a = -1, link_b = -1;
  std::vector<int> q;               ///< q indices of the grid axes (1–3)
  std::vector<double> lo, hi;       ///< grid range per axis (the joints' limits)
  int bits = 0;                     ///< 2^bits cells per axis
  std::vector<std::uint64_t> free;  ///< bit per cell (axis 0 fastest): 1 = certified apart
  /// true: built with the links' exact geometry (FCL distances): cells not certified count as
  /// colliding (conservative; they lie within the Lipschitz slack of contact). false: from
  /// the sphere covers only: cells not certified go on to the sphere test.
  bool exact = false;
  double certified = 0;         ///< fraction of cells certified
  std::size_t evaluations = 0;  ///< cover distances computed to build it
  /// The wall-clock safety net (PairTableSettings::max_seconds) ended the build, not the
  /// evaluation budget: the table depends on the machine's load that moment and is never
  /// written to the disk cache. Not stored in cache files (false when read back).
  bool wall_clock_cut = false;
};

struct SphereModel {
  /// Spheres of each link of the robot model it was made for (index = link index).
  std::vector<std::vector<Sphere>> link_spheres;
  /// Optional second, coarser conservative cover of each link (empty, or one list per link):
  /// the checker tests these first and looks at a link's fine spheres only where a coarse
  /// sphere meets something. Both covers must cover the link's geometry, or neither is
  /// conservative.
  std::vector<std::vector<Sphere>> link_coarse;
  /// Joint-space tables of self-collision pairs (see PairTable; may be empty).
  std::vector<PairTable> pair_tables;
  std::size_t num_spheres() const;
  std::size_t num_coarse_spheres() const;
};

/// Spheres of a spherized URDF, matched by link name to `model`'s links (links the file
/// does not name get none). Throws InputError when the file cannot be read, names a link
/// `model` lacks, or gives a link a collision geometry other than a sphere.
SphereModel load_sphere_model(const std::filesystem::path& spherized_urdf,
                              const robot::RobotModel& model);
SphereModel sphere_model_from_robot(const robot::RobotModel& spherized,
                                    const robot::RobotModel& model);

struct SphereCoverSettings {
  /// Clusters of triangles are split until their bounding sphere is at most this big (m).
  /// Smaller: more spheres, tighter fit. A single triangle (after subdivision) may exceed it.
  double max_radius = 0.04;
  /// Mesh triangles with a longer edge are cut in halves first (m), so long thin triangles
  /// do not force large spheres.
  double max_edge = 0.02;
  /// Meshes that enclose a volume (winding number ≈ 1 at interior points): spheres centred
  /// inside the solid that reach at most this far (m) outside its surface ("inner cover").
  /// 0, or a mesh with no interior: the surface-cluster cover above (max_radius, max_edge).
  double max_overshoot = 0.008;
  /// Inner cover: the surface is cut into pieces no longer than this (m); every piece lies
  /// inside one sphere (its three corners do). Pieces no interior sphere holds get their own
  /// bounding sphere.
  double piece_edge = 0.008;
  /// generate_sphere_model: overshoot of the coarse cover (SphereModel::link_coarse), m;
  /// 0: no coarse cover.
  double coarse_overshoot = 0.03;
};

/// Spheres covering `shape` (in the frame `shape.pose` is given in), conservatively:
///  - mesh: every triangle lies entirely inside at least one sphere (its three corners do,
///    and balls are convex), so the union covers the whole surface — what FCL tests for a
///    BVHModel; a shape touching a triangle therefore touches a sphere. Closed meshes get
///    the inner cover (max_overshoot): candidate balls centred inside the solid at several
///    depths under the surface, radius = distance to the surface + max_overshoot, chosen by
///    greedy set cover of the surface pieces, then shrunk to the pieces each one holds;
///  - cylinder, capsule (max_overshoot > 0): balls on the axis, each holding a slab of the
///    cylinder, as few as keep the lateral overshoot ≤ max_overshoot (capsules add their two
///    end balls); box (max_overshoot > 0): one layer of cells across its thinnest size, as
///    many as keep the overshoot past its two large faces ≤ max_overshoot, each inside its
///    circumscribed ball; with max_overshoot = 0: every point of the solid lies inside a
///    sphere (grid cells meeting the solid, each covered by its circumscribed sphere); sphere:
///    itself.
/// Radii are rounded up by 1e-9 m against floating-point error in the construction. A closed
/// mesh of 5,000 triangles or more gets its inner cover made in the mesh's own frame, kept in
/// the disk cache (cache::cache_dir(), under the mesh and the settings) and moved to the pose.
std::vector<Sphere> cover_shape(const Shape& shape, const SphereCoverSettings& settings = {});

/// Whether `table` certifies its links apart at configuration q (false outside its range).
bool pair_table_free(const PairTable& table, std::span<const double> q);

/// Whether `table` certifies its links apart at every configuration of the straight motion
/// a → b (every cell the motion passes through is certified; false when it leaves the range).
bool pair_table_free_along(const PairTable& table, std::span<const double> a,
                           std::span<const double> b);

struct PairTableSettings {
  int max_joints = 3;  ///< pairs whose relative pose depends on more joints get no table
  int bits_2d = 9;     ///< cells per axis 2^bits for tables over 1 or 2 joints
  int bits_3d = 5;     ///< and over 3 joints
  /// Build budget per table, in distance evaluations (deterministic: the same model on every
  /// machine); cells left open stay uncertified. The Panda's tables take 9k–51k.
  std::size_t max_evaluations = std::size_t{1} << 19;
  /// Wall-clock safety net per table (seconds); the evaluation budget normally ends first
  /// (a table that hits this one depends on the machine's speed).
  double max_seconds = 60.0;
  /// The caller's deadline (e.g. a command's budget): a table being built when it passes
  /// stops there (wall_clock_cut), and the tables after it are built no further than that.
  /// Not part of the cache key.
  Deadline stop;
  /// Exact tables: a block whose centre configuration touches is not refined below blocks of
  /// 2^stop_levels cells per axis (it is left uncertified: colliding).
  int stop_levels = 2;
  /// Tables over more joints than this stay sphere-cover tables even with exact geometry (a
  /// coarse 3-D grid would leave too much free space uncertified, i.e. colliding).
  int exact_max_joints = 2;
};

/// Builds PairTables for the given link pairs of `model` from the model's spheres (fine and
/// coarse covers) and, when `exact` is given (make_robot_bodies of `model`), the links' exact
/// geometry; skips pairs whose relative pose depends on more than max_joints joint values or
/// on an unlimited joint; replaces tables of the same pairs.
void add_pair_tables(SphereModel& spheres, const robot::RobotModel& model,
                     const std::vector<std::pair<int, int>>& link_pairs,
                     const PairTableSettings& settings = {}, const RobotBodies* exact = nullptr);

/// A conservative sphere model of every body in `links` (make_robot_bodies of `model`),
/// with exact pair tables for links.self_pairs (pair_tables: false to skip them).
SphereModel generate_sphere_model(const robot::RobotModel& model, const RobotBodies& links,
                                  const SphereCoverSettings& settings = {},
                                  bool pair_tables = true);

/// Largest distance (m) from `spheres` to the surface of the closed `mesh` outside it,
/// estimated at `samples_per_sphere` points on each sphere (for tests and reports): how far
/// the cover reaches into free space.
double max_cover_overshoot(const geometry::TriangleMesh& mesh, const std::vector<Sphere>& spheres,
                           int samples_per_sphere = 200);

/// Upper bound of the distance joint `j` of `model` can put its child link's origin from its
/// parent link's origin: the origin offset, plus a prismatic joint's largest displacement
/// (mimics resolved: |multiplier| · stroke + |offset|; +inf without limits).
double joint_offset_bound(const robot::RobotModel& model, int j);

/// How far a point fixed to link `link`, within `reach` (m) of the link's origin, can move when
/// the joint values change along a straight joint-space motion by Δq: at most
/// Σ_k coef[k] · |Δq[q[k]]| (m). Per joint on the way: revolute, |multiplier| times the
/// distance from its axis, bounded by the joint offsets down the chain plus `reach`;
/// prismatic, |multiplier|. With `other` ≥ 0 the bound is on the motion relative to a point
/// within `other_reach` of link `other`'s origin: only the joints of both chains below their
/// common ancestor count. An unlimited prismatic joint on the way makes coefficients infinite.
struct MotionBound {
  std::vector<int> q;        ///< q indices
  std::vector<double> coef;  ///< m per unit of |Δq[q[k]]|
};
MotionBound motion_bound(const robot::RobotModel& model, int link, double reach, int other = -1,
                         double other_reach = 0);

/// A sphere enclosing all of `spheres` (centred on their bounding box; {} when empty).
Sphere enclosing_sphere(std::span<const Sphere> spheres);

/// Smallest sphere (approximately; always enclosing) around points.
Sphere bounding_sphere(const std::vector<Vec3>& points);

}  // namespace pickplan::collision
