#include "pickplan/hand/closing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/rectangle_sweep.hpp"
#include "pickplan/hand/detail/closing_impl.hpp"
#include "pickplan/hand/distance.hpp"
#include "pickplan/hand/detail/hull2d.hpp"

namespace pickplan::hand {
namespace {

using geometry::Aabb;

// A convex polygon with a small fixed capacity (a triangle clipped by up to 6 planes).
struct Poly {
  std::array<Vec3, 12> v;
  int n = 0;
};

// Keeps the part of `p` with dot(x, a) <= b.
void clip(Poly& p, const Vec3& a, double b) {
  Poly out;
  for (int i = 0; i < p.n; ++i) {
    const Vec3& x = p.v[i];
    const Vec3& y = p.v[(i + 1) % p.n];
    const double dx = x.dot(a) - b, dy = y.dot(a) - b;
    if (dx <= 0) out.v[out.n++] = x;
    if ((dx < 0 && dy > 0) || (dx > 0 && dy < 0)) out.v[out.n++] = x + (dx / (dx - dy)) * (y - x);
    if (out.n >= 11) break;
  }
  p = out;
}

struct Box {
  Vec3 c;
  Eigen::Matrix3d R;  // columns: box axes in the object frame
  Vec3 h;             // half sizes
};

Box world_box(const Pose& link_in_object, const robot::Geometry& g) {
  const Pose T = link_in_object * g.origin;
  return {T.translation(), T.linear(), 0.5 * g.size};
}

Aabb box_aabb(const Box& b) {
  const Vec3 e = b.R.cwiseAbs() * b.h;
  Aabb a;
  a.extend(b.c - e);
  a.extend(b.c + e);
  return a;
}

// Does the box intersect the object surface? (a triangle clipped to the box is non-empty)
bool box_hits_object(const Box& b, const geometry::TriangleMesh& m, const geometry::MeshBvh& bvh) {
  bool hit = false;
  const double shrink = 1e-9;
  // Node culling: separating axes of the node's box (world axes) and of the oriented box.
  const Aabb bb = box_aabb(b);
  auto node_test = [&](const Vec3& lo, const Vec3& hi) {
    if ((lo.array() > bb.max.array()).any() || (hi.array() < bb.min.array()).any()) return false;
    const Vec3 c = 0.5 * (lo + hi) - b.c, e = 0.5 * (hi - lo);
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = b.R.col(k);
      if (std::abs(a.dot(c)) > b.h[k] + e.dot(a.cwiseAbs())) return false;
    }
    return true;
  };
  bvh.for_each_in(node_test, [&](std::uint32_t f) {
    // Separating axes of the box first (cheap), then the exact clip.
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = b.R.col(k);
      const double c = a.dot(b.c);
      const double x0 = a.dot(m.corner(f, 0)) - c, x1 = a.dot(m.corner(f, 1)) - c,
                   x2 = a.dot(m.corner(f, 2)) - c;
      if (std::min({x0, x1, x2}) > b.h[k] || std::max({x0, x1, x2}) < -b.h[k]) return true;
    }
    Poly p;
    for (int k = 0; k < 3; ++k) p.v[p.n++] = m.corner(f, k);
    for (int k = 0; k < 3 && p.n > 0; ++k) {
      const Vec3 a = b.R.col(k);
      clip(p, a, a.dot(b.c) + b.h[k] - shrink);
      if (p.n > 0) clip(p, -a, -a.dot(b.c) + b.h[k] - shrink);
    }
    if (p.n > 0) hit = true;
    return !hit;
  });
  return hit;
}

struct Finger {
  int link = -1;
  int joint = -1;    // the joint that moves it
  int q_index = -1;  // the driving independent joint
  double gain = 1;   // d(joint value)/d(q)
  double dir = 1;    // closing direction of q
};

// Joints moved by the closing entries `entries` (with their mimics): finger links and how.
std::vector<Finger> closing_fingers(const HandModel& hand, const std::vector<int>& entries) {
  const auto& K = hand.kinematics;
  std::vector<Finger> fingers;
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    const auto& J = K.joints[j];
    if (J.type == robot::JointType::kFixed) continue;
    const robot::JointDriver d = K.driver(static_cast<int>(j));
    const int qi = d.q;
    for (int e : entries) {
      const auto& c = hand.closing[e];
      if (c.q_index != qi || qi < 0) continue;
      fingers.push_back({J.child_link, static_cast<int>(j), qi, d.gain, c.direction});
    }
  }
  return fingers;
}

// Parallel jaws: every finger slides (prismatic) and is made of boxes.
bool is_parallel_jaw(const HandModel& hand, const std::vector<Finger>& fingers) {
  for (const auto& F : fingers) {
    if (hand.kinematics.joints[F.joint].type != robot::JointType::kPrismatic) return false;
    for (const auto& g : hand.kinematics.links[F.link].collision) {
      if (g.kind != robot::Geometry::Kind::kBox) return false;
    }
  }
  return !fingers.empty();
}

// Does link geometry g (at link pose P, object frame) intersect the object? Boxes: exact
// clipping; capsules and spheres: exact distance, or the segment inside a closed object.
bool geometry_hits_object(const HandModel& hand, const robot::Link& link, const Pose& P,
                          const robot::Geometry& g, const geometry::TriangleMesh& object,
                          const geometry::MeshBvh& bvh) {
  using Kind = robot::Geometry::Kind;
  if (g.kind == Kind::kBox) return box_hits_object(world_box(P, g), object, bvh);
  if (g.kind == Kind::kCapsule || g.kind == Kind::kSphere) {
    const auto c = detail::world_capsule(P, g);
    const auto d = capsule_mesh_distance(c.p0, c.p1, c.r, object, bvh, 1e-3);
    if (d.triangle != geometry::ClosestPoint::kNoTriangle && d.distance <= 0) return true;
    return bvh.inside(c.p0);
  }
  throw InputError("hand '" + hand.name + "': link '" + link.name +
                   "' has cylinder or mesh collision geometry; hand links need box, capsule or "
                   "sphere geometry");
}

// The sweep of the face of box b that leads a motion along u (one of its face normals) up to
// travel s_max: the face's rectangle at w = 0, the box's back face at w = -(box depth), w the
// travel. Throws `error()` if no face normal is u (the message is built only then: the sweeps
// run per closing and stay allocation-free).
template <class ErrorMessage>
geometry::RectangleSweep leading_face_sweep(const Box& b, const Vec3& u, double s_max,
                                            double tolerance, ErrorMessage&& error) {
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(b.R.col(i).dot(u)) > std::abs(b.R.col(k).dot(u))) k = i;
  }
  const double align = b.R.col(k).dot(u);
  if (std::abs(std::abs(align) - 1.0) > 1e-9) throw InputError(error());
  const Vec3 n = align > 0 ? Vec3(b.R.col(k)) : Vec3(-b.R.col(k));
  const int a1 = (k + 1) % 3, a2 = (k + 2) % 3;
  geometry::RectangleSweep q;
  q.origin = b.c + b.h[k] * n;
  q.u = b.R.col(a1);
  q.v = b.R.col(a2);
  q.w = u;
  q.u0 = -b.h[a1], q.u1 = b.h[a1];
  q.v0 = -b.h[a2], q.v1 = b.h[a2];
  q.w_min = -2 * b.h[k];
  q.w_max = s_max;
  q.collect = true;
  q.tolerance = tolerance;
  // Patches nearly parallel to the motion go triangle by triangle: which of their triangles
  // face the pad is then each triangle's own normal.
  q.patch_min_facing = 1e-5;
  return q;
}

// Hull of touching points in the plane ⟂ u, exact on a 1 nm integer grid (rounding merges the
// copies of a point that neighbouring triangles produce and makes collinear points exactly
// collinear; the 2 nm tolerance keeps points collinear on the surface, along a facet edge, off
// the hull whichever of them a sweep saw): grid holds point i with id i. Returns twice the
// hull's area, m².
template <class PointAt>
double touching_hull(std::size_t n, PointAt&& point_at, const Vec3& u,
                     std::vector<detail::GridPoint>& grid, std::vector<detail::HullVertex>& chain) {
  const Vec3 t1 = u.unitOrthogonal(), t2 = u.cross(t1);
  grid.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = point_at(i);
    grid.push_back({std::llround(p.dot(t1) * 1e9), std::llround(p.dot(t2) * 1e9),
                    static_cast<std::uint32_t>(i)});
  }
  detail::convex_hull_2d(grid, chain, 2.0);
  return detail::hull_area2(chain) * 1e-18;
}

// Ends a and b of a thin touching set of n points: the farthest pair of its hull's vertices
// (the diameter), or for collinear points (no hull) the point farthest from the first, then the
// point farthest from that one (exact; linear time, dense meshes give thousands of points).
// Returns their squared distance.
template <class PointAt>
double touching_ends(std::size_t n, PointAt&& point_at,
                     const std::vector<detail::HullVertex>& chain, std::size_t& a, std::size_t& b) {
  double far = 0;
  a = b = 0;
  if (chain.size() >= 3) {
    for (std::size_t i = 0; i < chain.size(); ++i)
      for (std::size_t j = i + 1; j < chain.size(); ++j) {
        const double d = (point_at(chain[i].id) - point_at(chain[j].id)).squaredNorm();
        if (d > far) far = d, a = chain[i].id, b = chain[j].id;
      }
    return far;
  }
  auto farthest = [&](std::size_t from) {
    std::size_t k = from;
    far = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = (point_at(i) - point_at(from)).squaredNorm();
      if (d > far) far = d, k = i;
    }
    return k;
  };
  a = farthest(0);
  b = farthest(a);
  return far;
}

struct Touch {
  Vec3 point;
  Vec3 normal;  // into the object
  double travel;
};
// First travel along u (unit, object frame) at which box b touches the object, exact for a box
// that moves along one of its face normals (the leading face swept up to s_max); +inf when
// nothing is hit, negative when the box already overlaps the object. With `touches`: the points
// of the facets facing the box within `tol` of that first touch.
double box_sweep_travel(const HandModel& hand, const std::string& link, const Box& b, const Vec3& u,
                        double s_max, const geometry::MeshBvh& bvh, double tol = 0,
                        std::vector<Touch>* touches = nullptr, bool use_patches = true) {
  geometry::RectangleSweep q = leading_face_sweep(b, u, s_max, tol, [&] {
    return "hand '" + hand.name + "': link '" + link +
           "' has a box that does not face the approach axis (TCP z); align one of its faces "
           "with it or use capsule geometry";
  });
  q.collect = touches != nullptr;
  q.use_patches = use_patches;
  if (!touches) return geometry::sweep_rectangle(bvh, q, geometry::NoSweepVisitor{});
  // Flat faces taken whole give their hull's corners, each as many times as the patch's
  // triangles have it (the contacts average over copies); faces turned away give none.
  struct Collect {
    const geometry::RectangleSweep& q;
    std::vector<Touch>& out;
    std::size_t before;
    double tol;
    void restart() { out.resize(before); }
    void patch(const geometry::MeshBvh::PlanarPatch& pp, double, double) {
      if (!(pp.normal.dot(q.w) < -1e-5)) return;
      for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
        const double t = (pp.hull[i] - q.origin).dot(q.w);
        for (std::uint32_t k = 0; k < pp.hull_corners[i]; ++k)
          out.push_back({pp.hull[i], -pp.normal, t});
      }
    }
    void polygon(const geometry::SweptPolygon& p) {
      if (!(p.normal->dot(q.w) < -1e-9)) return;
      for (int i = 0; i < p.n; ++i) {
        const double t = p.local[i].z();
        if (t <= p.best + tol) out.push_back({p.world[i], -*p.normal, t});
      }
    }
  } collect{q, *touches, touches->size(), tol};
  const double best = geometry::sweep_rectangle(bvh, q, collect);
  std::erase_if(*touches, [&](const Touch& t) { return t.travel > best + tol; });
  return best;
}

// Hot kernel (bench_closing): every parallel-jaw closing; the pads' sweeps, touches and patch
// hulls share reused buffers within one pass.
// Parallel-jaw closing (see closing.hpp); r.q holds the preshape. The triangles come from the
// BVH's own copies (those of the object mesh it was built from).
void close_parallel(const HandModel& hand, const geometry::MeshBvh& bvh, const Pose& base_in_object,
                    const robot::RobotData& data, const std::vector<Finger>& fingers,
                    const ClosingSettings& settings, ClosingResult& r) {
  const auto& K = hand.kinematics;
  const std::vector<double> q = r.q;
  ClosingSettings s = settings;
  s.patch_tolerance = std::max(s.patch_tolerance, hand.pad_compliance);
  for (const auto& F : fingers) r.finger_names.push_back(K.links[F.link].name);
  std::vector<double> travel_per_q(K.dof(), std::numeric_limits<double>::infinity());
  for (std::size_t fi = 0; fi < fingers.size(); ++fi) {
    const Finger& F = fingers[fi];
    const auto& J = K.joints[F.joint];
    // Motion of the finger per unit of q in the closing direction, object frame.
    const Vec3 axis_obj = (base_in_object * data.joint_frames[F.joint]).linear() * J.axis;
    const Vec3 move = axis_obj * (F.gain * F.dir);
    const double speed = move.norm();
    const Vec3 u = move / speed;
    // Travel limit: to the joint limit in the closing direction.
    const double qv = q[F.q_index];
    const auto& lead = K.joints[K.q_joints[F.q_index]];
    const double q_room = F.dir < 0 ? qv - lead.lower : lead.upper - qv;
    const double s_max = std::max(0.0, q_room) * speed;
    double best = std::numeric_limits<double>::infinity();
    // Clipped-polygon vertices within the tolerance of the first touch so far: candidate
    // contact points (reused buffers: thousands of points under a pad on dense meshes).
    // A mesh vertex shared by several touching triangles is one entry (dense meshes put
    // thousands of triangles under a pad: each vertex would come six times), with the sums of
    // its triangles' outward normals (those facing the pad, and all).
    struct Touch {
      Vec3 p;
      double s;
      const Vec3* normal;  // outward face normal of its first triangle (the BVH's copy)
      bool facing;         // some triangle it comes from faces the pad
      Vec3 n_facing = Vec3::Zero(), n_all = Vec3::Zero();  // sums of those triangles' normals
    };
    thread_local std::vector<Touch> touch;  // reused: hot kernel (bench_closing)
    touch.clear();
    // Per mesh vertex: the sweep that last took it (stamp) and its entry in `touch`.
    thread_local std::vector<std::uint32_t> vertex_stamp;  // reused: hot kernel (bench_closing)
    thread_local std::vector<std::uint32_t> vertex_entry;  // reused: hot kernel (bench_closing)
    thread_local std::uint32_t stamp = 0;  // reused: hot kernel (bench_closing)
    if (vertex_stamp.size() < bvh.num_mesh_vertices()) {
      vertex_stamp.assign(bvh.num_mesh_vertices(), 0);
      vertex_entry.resize(bvh.num_mesh_vertices());
    }

    // Planar patches (flat faces of CAD parts, BVH subtrees of coplanar triangles) that lie
    // wholly under the pad and wholly within the tolerance are taken whole: their hull's
    // vertices stand for all their vertices (the first touch, the extent and the hull of the
    // touching region are extremes of linear functions over them). A patch taken while the
    // first touch was still further away than the final one (of this box or another of the
    // finger's) may end beyond the final tolerance: then the sweep runs again triangle by
    // triangle.
    double patch_max_s = -std::numeric_limits<double>::infinity();
    // The normals at the corners of the patches' triangles that are not hull vertices (for
    // the mean normal of a line or point touch), facing the pad and all.
    Vec3 inner_facing = Vec3::Zero(), inner_all = Vec3::Zero();
    // The pad's travel and its touching points, one sweep per collision box of the finger.
    struct Collect {
      const geometry::RectangleSweep& q;
      std::vector<Touch>& touch;
      std::vector<std::uint32_t>& vertex_stamp;
      std::vector<std::uint32_t>& vertex_entry;
      std::uint32_t& stamp;
      Vec3& inner_facing;
      Vec3& inner_all;
      double& patch_max_s;
      double tol;
      void next_stamp() {
        if (++stamp == 0) {  // wrapped: no stale stamp may match
          std::fill(vertex_stamp.begin(), vertex_stamp.end(), 0);
          stamp = 1;
        }
      }
      // Adds a touching point; a mesh vertex (vid set) is one entry per sweep, its copies'
      // normals summed (the same position: the same travel).
      void add(const Vec3& p, double sv, const Vec3* normal, bool facing, const Vec3& n,
               const std::uint32_t* vid) {
        if (vid && vertex_stamp[*vid] == stamp) {
          Touch& t = touch[vertex_entry[*vid]];
          t.facing |= facing;
          if (facing) t.n_facing += n;
          t.n_all += n;
          return;
        }
        if (vid) {
          vertex_stamp[*vid] = stamp;
          vertex_entry[*vid] = static_cast<std::uint32_t>(touch.size());
        }
        touch.push_back({p, sv, normal, facing, facing ? n : Vec3(Vec3::Zero()), n});
      }
      void restart() {
        touch.clear();
        inner_facing = inner_all = Vec3::Zero();
        patch_max_s = -std::numeric_limits<double>::infinity();
        next_stamp();
      }
      void patch(const geometry::MeshBvh::PlanarPatch& pp, double, double hi) {
        patch_max_s = std::max(patch_max_s, hi);
        const bool facing = pp.normal.dot(q.w) < 0;
        std::uint32_t on_hull = 0;
        for (std::uint32_t i = 0; i < pp.hull_size; ++i) on_hull += pp.hull_corners[i];
        // The normals at the corners of its triangles that are not hull vertices.
        const Vec3 inner = static_cast<double>(3 * pp.triangles - on_hull) * pp.normal;
        if (facing) inner_facing += inner;
        inner_all += inner;
        for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
          const double sv = (pp.hull[i] - q.origin).dot(q.w);
          // The normals of the patch's triangles at this corner (as triangle by triangle).
          const Vec3 n = static_cast<double>(pp.hull_corners[i]) * pp.normal;
          add(pp.hull[i], sv, pp.stable_normal, facing, n, &pp.hull_ids[i]);
        }
      }
      void polygon(const geometry::SweptPolygon& p) {
        // Only faces turned toward the pad can be touched first (edge points shared with a
        // side face also belong to a facing triangle), and their normal is the contact's.
        const bool facing = p.normal->dot(q.w) < -1e-9;
        for (int i = 0; i < p.n; ++i) {
          const double sv = p.local[i].z();
          if (sv > q.w_max + tol || sv > p.best + tol) continue;
          add(p.world[i], sv, p.normal, facing, *p.normal,
              p.clipped ? nullptr : &p.vertex_ids[i]);
        }
      }
    };
    auto sweep_finger = [&](bool use_patches) {
      best = std::numeric_limits<double>::infinity();
      touch.clear();
      patch_max_s = -std::numeric_limits<double>::infinity();
      inner_facing = inner_all = Vec3::Zero();
      for (const auto& g : K.links[F.link].collision) {
        const Box b = world_box(base_in_object * data.link_poses[F.link], g);
        geometry::RectangleSweep q = leading_face_sweep(b, u, s_max, s.patch_tolerance, [&] {
          return "hand '" + hand.name + "': finger '" + K.links[F.link].name +
                 "' does not move along a face normal of its box";
        });
        q.use_patches = use_patches;
        Collect c{q,         touch,        vertex_stamp, vertex_entry, stamp,
                  inner_facing, inner_all, patch_max_s,  s.patch_tolerance};
        c.next_stamp();
        best = std::min(best, geometry::sweep_rectangle(bvh, q, c));
      }
    };
    sweep_finger(s.use_planar_patches);
    if (patch_max_s > best + s.patch_tolerance) sweep_finger(false);
    const bool touched = std::isfinite(best) && best <= s_max;
    const double travel = touched ? std::max(0.0, best) : s_max;
    r.finger_travel.push_back(travel);
    r.finger_touched.push_back(touched);
    if (best < 0) {  // the pad starts inside the object
      r.collision = true;
      if (r.collision_link.empty()) r.collision_link = K.links[F.link].name;
    }
    travel_per_q[F.q_index] = std::min(travel_per_q[F.q_index], travel / speed);
    if (!touched) continue;
    // Touching points: within tolerance of the first contact; their position moves with the
    // pad only along u, so the patch is their 2-D hull in the plane ⟂ u.
    thread_local std::vector<const Touch*> pts;  // reused: hot kernel (bench_closing)
    pts.clear();
    const Touch* first = nullptr;
    bool facing_only = true;  // pts are the facing triangles' (their normals alone count)
    for (int pass = 0; pass < 2 && pts.empty(); ++pass) {  // facing triangles first
      facing_only = pass == 0;
      for (const auto& t : touch) {
        if (t.s <= best + s.patch_tolerance && (t.facing || pass == 1)) {
          pts.push_back(&t);
          if (first == nullptr || t.s < first->s) first = &t;
        }
      }
    }
    // Sum of the outward normals of the triangles a touching point comes from.
    auto normal_sum = [&](const Touch& t) { return facing_only ? t.n_facing : t.n_all; };
    auto contact = [&](const Touch& t) {
      return HandContact{t.p, -*t.normal, F.link, static_cast<int>(fi), false};
    };
    thread_local std::vector<detail::GridPoint> grid;  // reused: hot kernel (bench_closing)
    thread_local std::vector<detail::HullVertex> chain;  // reused: hot kernel (bench_closing)
    auto point_at = [&](std::size_t i) -> const Vec3& { return pts[i]->p; };
    const double area2 = touching_hull(pts.size(), point_at, u, grid, chain);
    if (chain.size() >= 3 && area2 > 2 * s.min_patch_area) {
      // At most max_patch_points corners, those that shape the patch. A corner stands for its
      // copies (the first touched, lowest index, gives the point), with the mean of the inward
      // normals of the triangles they come from: the vertex normal over the touching facets.
      thread_local std::vector<std::size_t> alive;  // reused: hot kernel (bench_closing)
      detail::simplify_hull(chain, static_cast<std::size_t>(std::max(3, s.max_patch_points)),
                            alive);
      for (std::size_t i : alive) {
        const auto& c = chain[i];
        Vec3 n = Vec3::Zero();
        for (std::uint32_t k = c.first; k < c.last; ++k) n -= normal_sum(*pts[grid[k].id]);
        r.contacts.push_back(contact(*pts[c.id]));
        if (n.norm() > 1e-12) r.contacts.back().normal = n.normalized();
      }
    } else {
      // A single touch or a line (a pad along a cylinder): soft-finger contacts at the two ends
      // of the touching segment when it is at least `min_line_length` long, else one at the
      // first touch; normals averaged over the touching facets.
      Vec3 n = facing_only ? Vec3(-inner_facing) : Vec3(-inner_all);
      for (const Touch* p : pts) n -= normal_sum(*p);
      n = n.norm() > 1e-12 ? Vec3(n.normalized()) : Vec3(-*first->normal);
      std::size_t a, b;
      const double far = touching_ends(pts.size(), point_at, chain, a, b);
      if (std::sqrt(far) >= s.min_line_length) {
        for (std::size_t i : {a, b}) {
          HandContact c = contact(*pts[i]);
          c.normal = n;
          c.soft = true;
          r.contacts.push_back(c);
        }
      } else {
        HandContact one = contact(*first);
        one.normal = n;
        one.soft = true;
        r.contacts.push_back(one);
      }
    }
  }
  for (int i = 0; i < K.dof(); ++i) {
    if (std::isfinite(travel_per_q[i])) {
      for (const auto& F : fingers) {
        if (F.q_index == i) r.q[i] = q[i] + F.dir * travel_per_q[i];
      }
    }
  }
}

}  // namespace

namespace {

// Fingers with a touch.
int touching_fingers(const ClosingResult& r) {
  int n = 0;
  for (bool t : r.finger_touched) n += t;
  return n;
}

std::vector<int> closing_entries(const HandModel& hand, const std::string& preshape) {
  auto it = hand.preshape_semantics.find(preshape);
  if (it != hand.preshape_semantics.end() && !it->second.close.empty()) return it->second.close;
  std::vector<int> all(hand.closing.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return all;
}

struct Placed {
  std::vector<double> q;
  robot::RobotData data;
  Pose base_in_object;
};

/// The hand base in the TCP's frame: (palm_in_base * tcp)⁻¹ of an opened hand.
Pose tcp_to_base(const HandModel& hand, const Placed& p) {
  return (p.data.link_poses[hand.palm_link] * hand.tcp).inverse();
}

Placed place(const HandModel& hand, const std::string& preshape, const Pose& tcp_in_object) {
  Placed p{hand.preshape(preshape), robot::RobotData(hand.kinematics), Pose::Identity()};
  robot::forward_kinematics(hand.kinematics, p.data, p.q);
  // Object frame ← hand base frame: tcp_in_object = base_in_object * palm_in_base * tcp.
  p.base_in_object = tcp_in_object * tcp_to_base(hand, p);
  return p;
}

// The opened hand at `p` against the object: the first link in collision, or -1.
int first_collision(const HandModel& hand, const Placed& p, const geometry::TriangleMesh& object,
                    const geometry::MeshBvh& bvh) {
  const auto& K = hand.kinematics;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    for (const auto& g : K.links[l].collision) {
      if (geometry_hits_object(hand, K.links[l], p.base_in_object * p.data.link_poses[l], g, object,
                               bvh)) {
        return static_cast<int>(l);
      }
    }
  }
  return -1;
}

ClosingResult close_placed(const HandModel& hand, const geometry::TriangleMesh& object,
                           const geometry::MeshBvh& bvh, const Placed& p, const Pose& tcp,
                           const ClosingSettings& s, int collision_link) {
  const auto entries = closing_entries(hand, s.preshape);
  const auto fingers = closing_fingers(hand, entries);
  if (fingers.empty()) throw InputError("hand '" + hand.name + "': no finger is moved by closing");
  ClosingResult r;
  r.q = p.q;
  r.tcp = tcp;
  if (collision_link >= 0) {
    r.collision = true;
    r.collision_link = hand.kinematics.links[collision_link].name;
  }
  if (is_parallel_jaw(hand, fingers)) {
    close_parallel(hand, bvh, p.base_in_object, p.data, fingers, s, r);
  } else {
    detail::close_articulated(hand, object, bvh, p.base_in_object, entries, s, r);
  }
  r.status = touching_fingers(r) >= 2 ? Status::kOk : Status::kNoResult;
  return r;
}

// Is `link` one of the links whose contacts the closing already reported (a moving finger)?
bool closing_fingers_contain(const HandModel& hand, int link, const ClosingResult& r) {
  for (const auto& n : r.finger_names) {
    if (hand.kinematics.links[link].name == n) return true;
  }
  for (const auto& c : r.contacts) {
    if (c.link == link) return true;
  }
  return false;
}

// Contacts of a box resting on the object (all in the plane of its leading face, normal u):
// when the touching points span an area, the corners of their hull (at most max_patch_points,
// those that shape it; each with the mean normal of the touches there), else soft contacts at
// the two ends of a line at least min_line_length long, or one. Independent of the order the
// touches came in (a palm on a dense mesh reports thousands, most of them copies of a vertex
// shared by neighbouring triangles).
void add_box_contacts(int link, const std::vector<Touch>& touches, const Vec3& u,
                      const ClosingSettings& s, ClosingResult& r) {
  if (touches.empty()) return;
  // The hull lies in the plane of the box's leading face (normal u, the approach): the region
  // the face rests on, whatever the tessellation (a mean of the touches' normals would weigh
  // a flat face's vertices by how its triangles are cut). The mean normal is the normal of a
  // line or point touch.
  Vec3 n = Vec3::Zero();
  for (const auto& t : touches) n += t.normal;
  n = n.norm() > 1e-12 ? Vec3(n.normalized()) : touches[0].normal;
  thread_local std::vector<detail::GridPoint> grid;  // reused: hot kernel (bench_closing)
  thread_local std::vector<detail::HullVertex> chain;  // reused: hot kernel (bench_closing)
  auto point_at = [&](std::size_t i) -> const Vec3& { return touches[i].point; };
  const double area2 = touching_hull(touches.size(), point_at, u, grid, chain);
  if (chain.size() >= 3 && area2 > 2 * s.min_patch_area) {
    thread_local std::vector<std::size_t> kept;  // reused: hot kernel (bench_closing)
    detail::simplify_hull(chain, static_cast<std::size_t>(std::max(3, s.max_patch_points)), kept);
    for (std::size_t i : kept) {
      const auto& c = chain[i];
      Vec3 nc = Vec3::Zero();
      for (std::uint32_t k = c.first; k < c.last; ++k) nc += touches[grid[k].id].normal;
      nc = nc.norm() > 1e-12 ? Vec3(nc.normalized()) : touches[c.id].normal;
      r.contacts.push_back({touches[c.id].point, nc, link, -1, false});
    }
    return;
  }
  std::size_t a, b;
  const double far = touching_ends(touches.size(), point_at, chain, a, b);
  if (std::sqrt(far) >= s.min_line_length) {
    r.contacts.push_back({touches[a].point, n, link, -1, true});
    r.contacts.push_back({touches[b].point, n, link, -1, true});
  } else {
    r.contacts.push_back({touches[0].point, n, link, -1, true});
  }
}

}  // namespace

bool opened_hand_collides(const HandModel& hand, const geometry::TriangleMesh& object,
                          const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                          const std::string& preshape) {
  return first_collision(hand, place(hand, preshape, tcp_in_object), object, bvh) >= 0;
}

struct OpenedHand::State {
  const HandModel& hand;
  std::string preshape;
  Placed placed;     // base_in_object set per pose
  Pose to_base;      // tcp_to_base
  Pose last_tcp;     // the pose collides() last tested, and what it found
  int last_collision = -1;
  bool tested = false;
};

OpenedHand::OpenedHand(const HandModel& hand, const std::string& preshape)
    : s_(std::make_unique<State>(State{hand, preshape, place(hand, preshape, Pose::Identity()),
                                       Pose::Identity(), Pose::Identity()})) {
  s_->to_base = tcp_to_base(hand, s_->placed);
}
OpenedHand::~OpenedHand() = default;
OpenedHand::OpenedHand(OpenedHand&&) noexcept = default;
OpenedHand& OpenedHand::operator=(OpenedHand&&) noexcept = default;
const std::string& OpenedHand::preshape() const { return s_->preshape; }

bool OpenedHand::collides(const geometry::TriangleMesh& object, const geometry::MeshBvh& bvh,
                          const Pose& tcp_in_object) {
  State& S = *s_;
  S.placed.base_in_object = tcp_in_object * S.to_base;
  S.last_collision = first_collision(S.hand, S.placed, object, bvh);
  S.last_tcp = tcp_in_object;
  S.tested = true;
  return S.last_collision >= 0;
}

ClosingResult OpenedHand::close(const geometry::TriangleMesh& object, const geometry::MeshBvh& bvh,
                                const Pose& tcp_in_object, const ClosingSettings& settings) {
  Stopwatch clock;
  State& S = *s_;
  const ClosingSettings* s = &settings;
  ClosingSettings own;
  if (settings.preshape != S.preshape) {
    own = settings;
    own.preshape = S.preshape;
    s = &own;
  }
  // The pose collides() just tested: its answer stands.
  const bool known = S.tested && S.last_tcp.matrix() == tcp_in_object.matrix();
  if (!known) {
    S.placed.base_in_object = tcp_in_object * S.to_base;
    S.last_collision = first_collision(S.hand, S.placed, object, bvh);
    S.last_tcp = tcp_in_object;
    S.tested = true;
  }
  ClosingResult r =
      close_placed(S.hand, object, bvh, S.placed, tcp_in_object, *s, S.last_collision);
  r.time_s = clock.seconds();
  return r;
}

ClosingResult close_hand(const HandModel& hand, const geometry::TriangleMesh& object,
                         const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                         const ClosingSettings& s) {
  Stopwatch clock;
  const Placed p = place(hand, s.preshape, tcp_in_object);
  ClosingResult r =
      close_placed(hand, object, bvh, p, tcp_in_object, s, first_collision(hand, p, object, bvh));
  r.time_s = clock.seconds();
  return r;
}

namespace {

// A finger capsule of the opened hand on its approach, and the travel up to which it is
// certainly clear of the object.
struct ApproachCapsule {
  detail::Capsule c;
  double safe = 0;
};

struct CapsuleAdvance {
  double at = 0;       ///< travel reached
  int steps = 0;       ///< distance queries made
  bool touch = false;  ///< a capsule lies within the contact tolerance at `at`
};

// The capsules moved along u by conservative advancement, each queried again only once the
// travel passes where it was certainly clear, until one touches, the travel reaches
// min(travel, max_distance) (the boxes' first contact or the limit), or max_steps queries.
CapsuleAdvance advance_capsules(std::vector<ApproachCapsule>& rounds, const Vec3& u,
                                double travel, double max_distance,
                                const geometry::TriangleMesh& object, const geometry::MeshBvh& bvh,
                                const ClosingSettings& s) {
  const double tol = s.contact_tolerance;
  CapsuleAdvance r;
  while (r.steps < s.max_steps && !r.touch && !rounds.empty()) {
    double next = std::min(travel, max_distance);
    for (auto& rd : rounds) {
      if (rd.safe <= r.at) {
        ++r.steps;
        const auto d = capsule_mesh_distance(rd.c.p0 + r.at * u, rd.c.p1 + r.at * u, rd.c.r,
                                             object, bvh, 0.05, std::max(2e-3, 20 * tol));
        if (d.triangle != geometry::ClosestPoint::kNoTriangle && d.distance <= tol) {
          r.touch = true;
          break;
        }
        rd.safe = r.at + d.distance - 0.5 * tol;
      }
      next = std::min(next, rd.safe);
    }
    if (r.touch) break;
    if (next <= r.at) break;  // reached the box contact or the limit
    r.at = next;
    if (r.at >= std::min(travel, max_distance)) break;
  }
  return r;
}

}  // namespace

ClosingResult approach_and_close(const HandModel& hand, const geometry::TriangleMesh& object,
                                 const geometry::MeshBvh& bvh, const Pose& start_tcp,
                                 const ClosingSettings& s, const ApproachSettings& a) {
  Stopwatch clock;
  const auto& K = hand.kinematics;
  const Placed p0 = place(hand, s.preshape, start_tcp);
  const int hit = first_collision(hand, p0, object, bvh);
  if (hit >= 0) {  // starts in collision: report, do not move
    ClosingResult r = close_placed(hand, object, bvh, p0, start_tcp, s, hit);
    r.status = Status::kNoResult;
    r.time_s = clock.seconds();
    return r;
  }
  // Travel to first contact along the TCP's z axis (object frame).
  const Vec3 u = start_tcp.linear().col(2);
  double travel = std::numeric_limits<double>::infinity();
  std::vector<ApproachCapsule> rounds;
  // Touching points of the boxes that stop first (e.g. the palm), per link.
  std::vector<std::pair<int, std::vector<Touch>>> box_touch;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    const Pose P = p0.base_in_object * p0.data.link_poses[l];
    for (const auto& g : K.links[l].collision) {
      if (g.kind == robot::Geometry::Kind::kBox) {
        std::vector<Touch> t;
        const double bt =
            box_sweep_travel(hand, K.links[l].name, world_box(P, g), u, a.max_distance, bvh,
                             s.patch_tolerance, &t, s.use_planar_patches);
        if (bt < travel - s.patch_tolerance) box_touch.clear();
        if (bt <= travel + s.patch_tolerance) box_touch.emplace_back(static_cast<int>(l), t);
        travel = std::min(travel, bt);
      } else {
        rounds.push_back({detail::world_capsule(P, g), 0.0});
      }
    }
  }
  // Capsules: conservative advancement (speed 1 per metre of travel), lazily per capsule.
  const CapsuleAdvance adv = advance_capsules(rounds, u, travel, a.max_distance, object, bvh, s);
  const double at = adv.at;
  const int steps = adv.steps;
  const bool capsule_touch = adv.touch;
  // A touching capsule ends the approach; so does a stalled search (a capsule grazing the
  // object), conservatively where it stalled.
  if (capsule_touch || steps >= s.max_steps) travel = std::min(travel, at);
  ClosingResult r;
  if (!(travel <= a.max_distance)) {  // nothing ahead
    r = close_placed(hand, object, bvh, p0, start_tcp, s, -1);
    r.status = Status::kNoResult;
    r.steps += steps;
    r.time_s = clock.seconds();
    return r;
  }
  travel = std::max(0.0, travel);
  auto sem = hand.preshape_semantics.find(s.preshape);
  const bool precision = sem != hand.preshape_semantics.end() && sem->second.precision;
  double d = precision ? std::max(0.0, travel - a.precision_standoff) : travel;
  for (int attempt = 0;; ++attempt) {
    Pose tcp = start_tcp;
    tcp.translation() += d * u;
    const Placed p = place(hand, s.preshape, tcp);
    r = close_placed(hand, object, bvh, p, tcp, s, -1);
    if (d >= travel && !capsule_touch) {
      // The hand rests on a box (a palm): its touching region joins the contacts, as a patch
      // of point contacts or, for a single touch, one soft contact. Moving fingers have their own.
      bool on_palm = false;
      for (const auto& [link, touches] : box_touch) {
        if (closing_fingers_contain(hand, link, r)) continue;
        add_box_contacts(link, touches, u, s, r);
        on_palm = true;
      }
      // A hand resting on its palm holds with one finger against it (a thumb pinning a plate
      // to the palm): the palm counts as the second touching link. (A jaw's pad box that
      // stopped the approach is a finger, not a palm.)
      if (on_palm && r.status != Status::kOk && touching_fingers(r) >= 1) r.status = Status::kOk;
    }
    r.approach_travel = d;
    r.retries = attempt;
    r.steps += steps;
    if (r.status == Status::kOk || attempt >= a.max_retries) break;
    if (precision) {
      if (d >= travel) break;
      d = std::min(travel, d + a.precision_step);
    } else {
      d = std::max(0.0, d - a.retreat_step);
    }
  }
  r.time_s = clock.seconds();
  return r;
}

}  // namespace pickplan::hand
