#include "pickplan/hand/detail/distance.hpp"

#include <algorithm>
#include <cmath>

namespace pickplan::hand::detail {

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
  // Lower bound of the surface distance over a node: gap between the boxes minus r.
  // Lower bound of the surface distance over a node: the larger of the gap between the boxes
  // and the node centre's distance to the segment less the node's half diagonal, minus r.
  const Vec3 d = p1 - p0;
  const double dd = d.squaredNorm();
  auto bound = [&](const Vec3& lo, const Vec3& hi) {
    const Vec3 gap = (lo - smax).cwiseMax(smin - hi).cwiseMax(Vec3::Zero());
    const Vec3 c = 0.5 * (lo + hi);
    const double t = dd > 0 ? std::clamp((c - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
    const double around = (c - (p0 + t * d)).norm() - 0.5 * (hi - lo).norm();
    return std::max(gap.norm(), around) - r;
  };
  // The tree's own corner copies (in traversal order): the same triangles as the mesh's.
  (void)mesh;
  bvh.for_each_overlap_ordered_spheres(
      box, bound,
      [&](std::uint32_t f, const Vec3* P, const Vec3&,
          const geometry::MeshBvh::CentroidSphere& sphere) -> double {
        const Vec3 &a = P[0], &b = P[1], &c = P[2];
        // Cheap lower bound first: the segment's distance to the triangle's bounding sphere
        // (about its centroid, kept with the tree).
        const Vec3& m = sphere.centre;
        const double rho = sphere.radius;
        const double t = dd > 0 ? std::clamp((m - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
        const double lower = (m - (p0 + t * d)).norm() - rho - r;
        if (lower >= out.distance) return out.distance;
        if (lower >= exact_below) {  // far: the bound stands in for the distance (see header)
          out.distance = lower;
          out.triangle = geometry::ClosestPoint::kNoTriangle;
          return out.distance;
        }
        const auto st = segment_triangle(p0, p1, a, b, c);
        if (st.distance - r < out.distance) {
          out.distance = st.distance - r;
          out.on_axis = st.on_segment;
          out.on_mesh = st.on_triangle;
          out.triangle = f;
        }
        return out.distance;
      });
  return out;
}

}  // namespace pickplan::hand::detail
