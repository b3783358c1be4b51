#include "pickplan/hand/distance.hpp"

#include <algorithm>
#include <cmath>

namespace pickplan::hand {

void closest_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                             Vec3& on_p, Vec3& on_q) {
  // Ericson, Real-Time Collision Detection 5.1.9.
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kEps = 1e-30;
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) {
    s = t = 0;
  } else if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  on_p = p0 + s * d1;
  on_q = q0 + t * d2;
}

SegmentTriangle segment_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                                 const Vec3& c) {
  SegmentTriangle best;
  // Crossing: the segment pierces the triangle's plane inside the triangle.
  const Vec3 n = (b - a).cross(c - a);
  const double s0 = n.dot(p0 - a), s1 = n.dot(p1 - a);
  if (n.squaredNorm() > 0 && ((s0 <= 0 && s1 >= 0) || (s0 >= 0 && s1 <= 0)) && s0 != s1) {
    const Vec3 x = p0 + (s0 / (s0 - s1)) * (p1 - p0);
    if (n.dot((b - a).cross(x - a)) >= 0 && n.dot((c - b).cross(x - b)) >= 0 &&
        n.dot((a - c).cross(x - c)) >= 0) {
      best.distance = 0;
      best.on_segment = best.on_triangle = x;
      return best;
    }
  }
  best.distance = std::numeric_limits<double>::infinity();
  auto consider = [&best](const Vec3& on_s, const Vec3& on_t) {
    const double d = (on_s - on_t).norm();
    if (d < best.distance) {
      best.distance = d;
      best.on_segment = on_s;
      best.on_triangle = on_t;
    }
  };
  consider(p0, geometry::closest_point_on_triangle(p0, a, b, c).point);
  consider(p1, geometry::closest_point_on_triangle(p1, a, b, c).point);
  const Vec3* v[3] = {&a, &b, &c};
  for (int k = 0; k < 3; ++k) {
    Vec3 on_s, on_t;
    closest_segment_segment(p0, p1, *v[k], *v[(k + 1) % 3], on_s, on_t);
    consider(on_s, on_t);
  }
  return best;
}

namespace {
constexpr double kBoundSlack = 0.25;  // a bound stands in when its error is within this share
}  // namespace

// Hot kernel (bench_closing): every conservative-advancement step of the articulated closing;
// one BVH descent with its bounds and stack local, allocation-free.
CapsuleDistance capsule_mesh_distance(const Vec3& p0, const Vec3& p1, double r,
                                      const geometry::TriangleMesh& mesh,
                                      const geometry::MeshBvh& bvh, double cap,
                                      double exact_below) {
  CapsuleDistance out;
  out.distance = cap;
  const Vec3 smin = p0.cwiseMin(p1), smax = p0.cwiseMax(p1);
  geometry::Aabb box;
  box.extend(smin - Vec3::Constant(r + cap));
  box.extend(smax + Vec3::Constant(r + cap));
  // Lower bounds use that the distance to the segment, f, is convex with a unit gradient u
  // (from the closest point on the segment): f(x) >= f(c) + u . (x - c) for any point c.
  // Over a node: the larger of the gap between the boxes and f at the node centre less the
  // box's half extent along u, minus r.
  const Vec3 d = p1 - p0;
  const double dd = d.squaredNorm();
  // x less its nearest point on the segment.
  auto off_segment = [&](const Vec3& x) -> Vec3 {
    const double t = dd > 0 ? std::clamp((x - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
    return x - (p0 + t * d);
  };
  auto bound = [&](const Vec3& lo, const Vec3& hi) {
    const Vec3 gap = (lo - smax).cwiseMax(smin - hi).cwiseMax(Vec3::Zero());
    const Vec3 c = 0.5 * (lo + hi);
    const Vec3 w = off_segment(c);
    const double f = w.norm();
    const Vec3 h = 0.5 * (hi - lo);
    double around = f > 0 ? f - (w.cwiseAbs().dot(h)) / f : -h.norm();
    // The same bound at the box point nearest the segment point nearest the centre: on the
    // box's face toward the segment, tight for flat boxes (a sheet's leaves).
    const Vec3 e = (c - w).cwiseMax(lo).cwiseMin(hi);
    const Vec3 we = off_segment(e);
    const double fe = we.norm();
    if (fe > 0) {
      const Vec3 lo_off = lo - e, hi_off = hi - e;
      double drop = 0;
      for (int i = 0; i < 3; ++i) drop += std::min(we[i] * lo_off[i], we[i] * hi_off[i]);
      around = std::max(around, fe + drop / fe);
    }
    return std::max(gap.norm(), around) - r;
  };
  // The tree's own corner copies (in traversal order): the same triangles as the mesh's.
  (void)mesh;
  // Pruning level: the running distance while it is below exact_below (exact there) or
  // nothing has been found within cap; otherwise, where only a bound is wanted, nodes and
  // triangles within kBoundSlack of it are skipped too, and the distance returned is lowered
  // to the lowest level so used (see the end).
  double relaxed = std::numeric_limits<double>::infinity();
  auto prune = [&] {
    if (out.distance <= exact_below || out.distance >= cap) return out.distance;
    const double level = std::max(exact_below, (1 - kBoundSlack) * out.distance);
    relaxed = std::min(relaxed, level);
    return level;
  };
  bvh.for_each_overlap_ordered_spheres(
      box, bound,
      [&](std::uint32_t f, const Vec3* P, const Vec3&,
          const geometry::MeshBvh::CentroidSphere& sphere) -> double {
        const Vec3 &a = P[0], &b = P[1], &c = P[2];
        // Cheap lower bound first, at the triangle's centroid (its sphere is kept with the tree).
        const Vec3& m = sphere.centre;
        const double rho = sphere.radius;
        const Vec3 w = off_segment(m);
        const double fm = w.norm();
        // Segment-to-triangle lower bound: the linear (gradient) bound at the centroid, at
        // least the bounding sphere's f - rho.
        const double axis_lower =
            fm > 0 ? fm + std::min({w.dot(a - m), w.dot(b - m), w.dot(c - m)}) / fm : -rho;
        double lower = axis_lower - r;
        if (lower >= prune()) return prune();
        // A bound stands in for the distance when it is at least exact_below and within a
        // quarter of itself of the truth (error at most f - axis_lower: the centroid lies on the
        // triangle).
        double error = fm - axis_lower;
        if (lower < exact_below || error > kBoundSlack * lower) {
          if (axis_lower > 0) {
            // Tighter near the surface: the distance to the segment is convex with a gradient
            // that is (1 / axis_lower)-Lipschitz over the triangle, so over the triangle it is
            // at least its smallest vertex value less rho^2 / (2 axis_lower) (the quadratic
            // upper bound at each vertex, weighted by the barycentric coordinates; the
            // weighted squared vertex distances are at most rho^2 about the centroid).
            const double dv =
                std::sqrt(std::min({off_segment(a).squaredNorm(), off_segment(b).squaredNorm(),
                                    off_segment(c).squaredNorm()}));
            const double sag = rho * rho / (2 * axis_lower);
            if (dv - sag - r > lower) {
              lower = dv - sag - r;
              error = sag;
              if (lower >= prune()) return prune();
            }
          }
        }
        if (lower >= exact_below && error <= kBoundSlack * lower) {
          out.distance = lower;
          out.triangle = geometry::ClosestPoint::kNoTriangle;
          return prune();
        }
        const auto st = segment_triangle(p0, p1, a, b, c);
        if (st.distance - r < out.distance) {
          out.distance = st.distance - r;
          out.on_axis = st.on_segment;
          out.on_mesh = st.on_triangle;
          out.triangle = f;
        }
        return prune();
      });
  if (relaxed < out.distance) {
    out.distance = relaxed;
    out.triangle = geometry::ClosestPoint::kNoTriangle;
  }
  return out;
}

}  // namespace pickplan::hand
