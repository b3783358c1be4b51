#include "pickplan/grasp/detail/medial_jaw.hpp"

#include <algorithm>
#include <cmath>

#include "pickplan/robot/robot_model.hpp"

namespace pickplan::grasp::detail {

HandShape hand_shape(const HandModel& hand, const std::string& preshape) {
  HandShape hs;
  const auto& K = hand.kinematics;
  hs.parallel = !hand.closing.empty();
  for (const auto& cj : hand.closing)
    hs.parallel &= K.joints[K.q_joints[cj.q_index]].type == robot::JointType::kPrismatic;
  if (hand.palm_link < 0) return hs;
  robot::RobotData data(K);
  const auto& q = hand.preshape(preshape);
  if (static_cast<int>(q.size()) != K.dof()) return hs;
  robot::forward_kinematics(K, data, q);
  const Pose tcp_inv = (data.link_poses[hand.palm_link] * hand.tcp).inverse();
  std::vector<int> path;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    robot::joint_path(K, -1, static_cast<int>(l), path);
    const bool moving = std::any_of(path.begin(), path.end(), [&](int j) {
      return K.joints[j].type != robot::JointType::kFixed;
    });
    for (const auto& g : K.links[l].collision) {
      Vec3 half;
      switch (g.kind) {
        case robot::Geometry::Kind::kBox:
          half = 0.5 * g.size;
          break;
        case robot::Geometry::Kind::kCylinder:
          half = Vec3(g.radius, g.radius, 0.5 * g.length);
          break;
        case robot::Geometry::Kind::kSphere:
          half = Vec3::Constant(g.radius);
          break;
        case robot::Geometry::Kind::kCapsule:
          half = Vec3(g.radius, g.radius, 0.5 * g.length + g.radius);
          break;
        default:
          continue;  // meshes: no extent known here (the driver's exact check still runs)
      }
      const Pose T = tcp_inv * data.link_poses[l] * g.origin;
      TcpBox b;
      b.lo = Vec3::Constant(1e9);
      b.hi = Vec3::Constant(-1e9);
      for (int c = 0; c < 8; ++c) {
        const Vec3 corner((c & 1) ? half.x() : -half.x(), (c & 2) ? half.y() : -half.y(),
                          (c & 4) ? half.z() : -half.z());
        const Vec3 x = T * corner;
        b.lo = b.lo.cwiseMin(x);
        b.hi = b.hi.cwiseMax(x);
      }
      (moving ? hs.fingers : hs.palm).push_back(b);
    }
  }
  for (std::size_t i = 0; i < hs.fingers.size(); ++i) {
    const double cy = 0.5 * (hs.fingers[i].lo.y() + hs.fingers[i].hi.y());
    int& slot = cy > 0 ? hs.finger_pos : hs.finger_neg;
    // The finger whose inner face is nearest the closing axis holds the pad.
    auto inner = [&](int k) { return cy > 0 ? hs.fingers[k].lo.y() : -hs.fingers[k].hi.y(); };
    if (slot < 0 || inner(static_cast<int>(i)) < inner(slot)) slot = static_cast<int>(i);
  }
  if (hs.finger_pos < 0 || hs.finger_neg < 0) hs.parallel = false;  // not a two-pad jaw
  if (!hs.parallel && !hs.fingers.empty()) {
    // Articulated hands as a virtual jaw: the fingers on each side of the closing axis merged
    // into one box (their inner faces the pads); the approach to first contact ends where the
    // opened hand is just free, as the retreat of a jaw does.
    TcpBox side[2];
    bool has[2] = {false, false};
    for (const auto& f : hs.fingers) {
      const int k = 0.5 * (f.lo.y() + f.hi.y()) > 0 ? 0 : 1;
      if (!has[k]) side[k] = f;
      side[k].lo = side[k].lo.cwiseMin(f.lo);
      side[k].hi = side[k].hi.cwiseMax(f.hi);
      has[k] = true;
    }
    // Only fingers that stand in front of the palm at the open preshape (longer along the
    // approach than across) close like jaws; a flat open hand (fingers along y) does not.
    double palm_front = -1e9;
    for (const auto& b : hs.palm) palm_front = std::max(palm_front, b.hi.z());
    auto standing = [&](const TcpBox& b) {
      return b.hi.z() - std::max(b.lo.z(), palm_front) > b.hi.y() - b.lo.y();
    };
    if (has[0] && has[1] && side[0].lo.y() > 0 && side[1].hi.y() < 0 && standing(side[0]) &&
        standing(side[1])) {
      hs.fingers = {side[0], side[1]};
      hs.finger_pos = 0;
      hs.finger_neg = 1;
      hs.virtual_jaw = true;
    }
  }
  return hs;
}

// Hot kernel (bench_grasps): one pad of every parallel-jaw proposal; one pass over the
// sweep's polygons with the touch bookkeeping local, allocation-free once warm.
PrismHit prism_sweep(const ObjectContext& obj, geometry::RectangleSweep q,
                     double facing_cos) {
  q.collect = q.tolerance > 0;
  q.behind = geometry::RectangleSweep::Behind::kSkip;
  const double tol = q.tolerance;
  // The polygons (and patches taken whole) that reach within tol of the lowest w so far; the
  // final cut filters them below.
  struct Candidate {
    std::uint32_t f;
    std::uint32_t first;  // its clipped polygon: points[first, first + n)
    int n;
    double w;
  };
  struct PatchCandidate {
    geometry::MeshBvh::PlanarPatch patch;
    std::uint32_t first;  // its hull corners in (u, v, w): points[first, first + hull_size)
    double w_hi;
  };
  thread_local std::vector<Candidate> candidates;  // reused: hot kernel (bench_grasps)
  thread_local std::vector<Vec3> points;  // reused: hot kernel (bench_grasps)
  thread_local std::vector<PatchCandidate> patch_candidates;  // reused: hot kernel (bench_grasps)
  struct Collect {
    const geometry::RectangleSweep& q;
    void restart() {
      candidates.clear();
      points.clear();
      patch_candidates.clear();
    }
    void patch(const geometry::MeshBvh::PlanarPatch& pp, double, double hi) {
      patch_candidates.push_back({pp, static_cast<std::uint32_t>(points.size()), hi});
      for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
        const Vec3 d = pp.hull[i] - q.origin;
        points.emplace_back(d.dot(q.u), d.dot(q.v), d.dot(q.w));
      }
    }
    void polygon(const geometry::SweptPolygon& p) {
      candidates.push_back({p.face, static_cast<std::uint32_t>(points.size()), p.n, p.w_lo});
      points.insert(points.end(), p.local, p.local + p.n);
    }
  } collect{q};
  collect.restart();
  const double best = geometry::sweep_rectangle(obj.bvh, q, collect);
  PrismHit r;
  if (!std::isfinite(best)) return r;
  r.found = true;
  r.w = best;
  if (!q.collect) return r;
  const double cut = r.w + tol;
  r.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  r.hi = -r.lo;
  r.lo_all = r.lo;
  r.hi_all = r.hi;
  for (const Candidate& cand : candidates) {
    if (!(cand.w <= cut)) continue;
    const std::uint32_t f = cand.f;
    const Vec3* poly = points.data() + cand.first;
    const int n = cand.n;
    r.normal_all += obj.mesh.face_normal(f);
    for (int i = 0; i < n; ++i) {
      if (poly[i].z() > cut) continue;
      r.lo_all = r.lo_all.cwiseMin(poly[i]);
      r.hi_all = r.hi_all.cwiseMax(poly[i]);
    }
    if (-obj.mesh.face_normal(f).dot(q.w) < facing_cos) continue;  // not facing the sweep
    r.normal += obj.mesh.face_area(f) * obj.mesh.face_normal(f);
    {
      const Vec3 fn = obj.mesh.face_normal(f);
      bool dup = false;
      for (int i = 0; i < r.n_facets; ++i) dup |= r.facets[i].dot(fn) > 0.999;
      if (!dup && r.n_facets < PrismHit::kMaxFacets) r.facets[r.n_facets++] = fn;
    }
    for (int i = 0; i < n; ++i) {
      if (poly[i].z() > cut) continue;
      r.lo = r.lo.cwiseMin(poly[i]);
      r.hi = r.hi.cwiseMax(poly[i]);
    }
  }
  for (const PatchCandidate& pc : patch_candidates) {
    const auto& pp = pc.patch;
    const Vec3* poly = points.data() + pc.first;
    r.normal_all += pp.normal_sum;
    for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
      r.lo_all = r.lo_all.cwiseMin(poly[i]);
      r.hi_all = r.hi_all.cwiseMax(poly[i]);
    }
    if (-pp.normal.dot(q.w) < facing_cos) continue;  // not facing the sweep
    r.normal += pp.area_normal;
    bool dup = false;
    for (int i = 0; i < r.n_facets; ++i) dup |= r.facets[i].dot(pp.normal) > 0.999;
    if (!dup && r.n_facets < PrismHit::kMaxFacets) r.facets[r.n_facets++] = pp.normal;
    for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
      r.lo = r.lo.cwiseMin(poly[i]);
      r.hi = r.hi.cwiseMax(poly[i]);
    }
  }
  if (r.normal_all.norm() > 1e-300) r.normal_all.normalize();
  if (!(r.normal.norm() > 1e-300)) {
    r.found = facing_cos < -1;  // touched only by facets that face away (an edge or corner)
    r.normal = Vec3::Zero();
    return r;
  }
  r.normal.normalize();
  return r;
}


// Hot kernel (bench_grasps): every parallel-jaw proposal of the medial planners; the retreat
// loop keeps its sweeps' results in locals across its steps.
JawCheck jaw_check(const ObjectContext& obj, const HandShape& hs, const Vec3& start,
                   const Vec3& approach, const Vec3& closing, double depth0, double max_retreat,
                   double cone_cos, double centre_cone_cos, double patch_tol, double max_width) {
  JawCheck r;
  const Vec3 Z = approach.normalized();
  const Vec3 Y = (closing - closing.dot(Z) * Z).normalized();
  const Vec3 X = Y.cross(Z);
  const double L = obj.mesh.bounds().diagonal() + 1.0;
  const double margin = 5e-4;
  // (0) From the site (a ball centre) both ways along the closing axis: the two surface points
  // must face each other within the friction cones (antipodal).
  {
    geometry::Ray ray;
    ray.origin = start;
    ray.tmin = 0;
    ray.tmax = L;
    ray.dir = Y;
    const auto hp = obj.rays.intersect(ray);
    ray.dir = -Y;
    const auto hn = obj.rays.intersect(ray);
    // Across the site's ball: the chord through the site along the closing axis at most
    // max_width (a closing across some other, wider extent of the part, e.g. along a plate,
    // is not what this site proposes).
    if (!hp.hit || !hn.hit || hp.t + hn.t > max_width) {
      r.fail = JawCheck::Fail::kWidth;
      return r;
    }
    if (hp.normal.dot(Y) < centre_cone_cos || hn.normal.dot(-Y) < centre_cone_cos) {
      r.fail = JawCheck::Fail::kCone;  // the normals let the caller re-aim the closing axis
      r.normal_pos = hp.normal;
      r.normal_neg = hn.normal;
      return r;
    }
  }
  double d = depth0;
  for (const auto* boxes : {&hs.palm, &hs.fingers}) {
    for (const auto& b : *boxes) {
      const auto h = prism_sweep(obj, {.origin = start, .u = X, .v = Y, .w = Z, .u0 = b.lo.x(),
                                       .u1 = b.hi.x(), .v0 = b.lo.y(), .v1 = b.hi.y(),
                                       .w_min = -L, .w_max = d + b.hi.z() + margin});
      if (h.found) d = std::min(d, h.w - b.hi.z() - margin);
    }
  }
  if (depth0 - d > max_retreat) {
    r.fail = JawCheck::Fail::kRetreat;
    return r;
  }
  r.depth = d;
  double palm_front = -1e9;
  for (const auto& b : hs.palm) palm_front = std::max(palm_front, b.hi.z());
  const Vec3 tcp = start + d * Z;
  constexpr double min_line_ = 5e-3;  // m: the closing's min_line_length default
  // Pad of finger f on side `side` (+1: at +y, closing along -y): sweep its face toward y = 0.
  double patch_lo[2][2], patch_hi[2][2], touch_y[2];  // per side: (x, z) range, y of the touch
  bool edge_touch = false;  // a pad touches only facets outside its friction cone
  auto touch = [&](const TcpBox& f, double side, Vec3& point, Vec3& normal) {
    const double y_in = side > 0 ? f.lo.y() : -f.hi.y();  // distance of the face from the axis
    const double z_lo = std::max(f.lo.z(), palm_front);
    // Frame (X, Z, -side·Y) at the TCP: w = -side·y, the face at w = -y_in moves toward w = 0.
    const auto h = prism_sweep(obj,
                                {.origin = tcp, .u = X, .v = Z, .w = -side * Y, .u0 = f.lo.x(),
                                 .u1 = f.hi.x(), .v0 = z_lo, .v1 = f.hi.z(),
                                 .w_min = -y_in - margin, .w_max = 1e-4, .tolerance = patch_tol},
                                cone_cos);
    if (!h.found) {
      edge_touch |= std::isfinite(h.w);
      return false;
    }
    // A touching region shorter than the closing's line length in both directions is one
    // soft contact whose normal the closing averages over every facet there: that mean must
    // face the pad too (a pad meeting a corner or a short edge).
    const double extent = std::max(h.hi_all.x() - h.lo_all.x(), h.hi_all.y() - h.lo_all.y());
    if (extent < min_line_ && h.normal_all.dot(-side * -Y) < cone_cos) {
      edge_touch = true;
      return false;
    }
    const int k = side > 0 ? 0 : 1;
    patch_lo[k][0] = h.lo.x(), patch_hi[k][0] = h.hi.x();
    patch_lo[k][1] = h.lo.y(), patch_hi[k][1] = h.hi.y();
    touch_y[k] = -side * h.w;
    point =
        tcp + 0.5 * (h.lo.x() + h.hi.x()) * X + 0.5 * (h.lo.y() + h.hi.y()) * Z + touch_y[k] * Y;
    normal = h.normal;
    return true;
  };
  const bool tp = touch(hs.fingers[hs.finger_pos], 1, r.contact_pos, r.normal_pos);
  const bool tn = touch(hs.fingers[hs.finger_neg], -1, r.contact_neg, r.normal_neg);
  if (edge_touch) {
    r.fail = JawCheck::Fail::kCone;
    return r;
  }
  if (!tp || !tn) {
    r.fail = JawCheck::Fail::kMiss;
    return r;
  }
  if ((r.contact_pos - r.contact_neg).dot(Y) <= 1e-6) {
    r.fail = JawCheck::Fail::kWidth;
    return r;
  }
  // The pads push along ∓Y: each touch's normal must lie within the friction cone about the
  // closing axis (pad patches hold along it; the contacts' offsets across the pad are taken
  // by the patch, not by a point-contact line).
  if (r.normal_pos.dot(Y) < cone_cos || r.normal_neg.dot(-Y) < cone_cos) {
    r.fail = JawCheck::Fail::kCone;
    return r;
  }
  // The squeeze: some line between the two touching regions must lie inside both friction
  // cones (about the surfaces' normals). Each region is its (x, z) range on the pad at the
  // touch's y; a 3 × 3 grid of points on each is tried pairwise.
  auto region_point = [&](int k, int i, int j) {
    const double x = patch_lo[k][0] + 0.5 * i * (patch_hi[k][0] - patch_lo[k][0]);
    const double z = patch_lo[k][1] + 0.5 * j * (patch_hi[k][1] - patch_lo[k][1]);
    return Vec3(tcp + x * X + z * Z + touch_y[k] * Y);
  };
  bool squeeze = false;
  for (int p = 0; p < 9 && !squeeze; ++p) {
    const Vec3 a = region_point(0, p / 3, p % 3);
    for (int q = 0; q < 9 && !squeeze; ++q) {
      const Vec3 u = a - region_point(1, q / 3, q % 3);
      const double n = u.norm();
      squeeze =
          n > 1e-9 && r.normal_pos.dot(u) >= cone_cos * n && -r.normal_neg.dot(u) >= cone_cos * n;
    }
  }
  if (!squeeze) {
    r.fail = JawCheck::Fail::kCone;
    return r;
  }
  r.ok = true;
  return r;
}

bool approach_check(const ObjectContext& obj, const Vec3& centre, const Vec3& approach,
                    const Vec3& closing, double reach, double radius, double clearance) {
  const Vec3 Z = approach.normalized();
  const Vec3 Y = (closing - closing.dot(Z) * Z).normalized();
  const Vec3 X = Y.cross(Z);
  const double diag = std::max(1e-3, obj.mesh.bounds().diagonal());
  geometry::Ray ray;
  ray.origin = centre;
  ray.dir = -Z;
  ray.tmin = 0;
  ray.tmax = clearance;
  const auto exit = obj.rays.intersect(ray);
  if (!exit.hit) return false;  // the centre is not inside the object
  ray.origin = exit.point;
  ray.tmin = 1e-6 * diag;
  ray.tmax = clearance;
  if (obj.rays.occluded(ray)) return false;
  // Rearmost object point along lines around the centre over the hand's reach.
  const double L = 2 * diag + 0.5;
  const double allowed = exit.t + std::max(radius, 0.005);
  ray.dir = Z;
  ray.tmin = 0;
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    ray.origin = centre + reach * (std::cos(a) * X + std::sin(a) * Y) - L * Z;
    ray.tmax = L;
    const auto h = obj.rays.intersect(ray);
    if (h.hit && L - h.t > allowed) return false;
  }
  return true;
}

}  // namespace pickplan::grasp::detail
