// Inscribed (medial) balls of a solid by the shrinking-ball method; see medial_axis.hpp.
#include "pickplan/geometry/medial_axis.hpp"

#include <algorithm>
#include <cmath>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/sampling.hpp"

namespace pickplan::geometry {

namespace {

// The triangles around each vertex: those of vertex v are faces[first[v], first[v + 1]).
struct VertexFaces {
  std::vector<std::uint32_t> first, faces;

  explicit VertexFaces(const TriangleMesh& mesh)
      : first(mesh.num_vertices() + 1, 0), faces(3 * mesh.triangles().size()) {
    const auto& tris = mesh.triangles();
    for (const auto& t : tris)
      for (int k = 0; k < 3; ++k) ++first[t[k] + 1];
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) first[v + 1] += first[v];
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::uint32_t f = 0; f < tris.size(); ++f)
      for (int k = 0; k < 3; ++k) faces[fill[tris[f][k]]++] = f;
  }
};

// The shrinking ball of one sample: radius, the point that stopped it and its face, whether
// that point lies on the surface's rim, and whether it converged.
struct Shrunk {
  double r = 0;
  Vec3 q = Vec3::Zero();
  std::uint32_t q_tri = ClosestPoint::kNoTriangle;
  bool q_rim = false;
  bool ok = true;
};

// What the balls of one mesh share: the mesh, its queries, the settings and the adjacency.
struct MedialSearch {
  const TriangleMesh& mesh;
  const MeshBvh& bvh;
  const RayCaster& rays;
  const MedialBallSettings& s;
  const Deadline& deadline;
  const std::vector<Tri>& tris;
  const VertexFaces adj;
  const double diag, eps;
  const double crease = std::cos(30.0 * M_PI / 180.0);

  MedialSearch(const TriangleMesh& m, const MeshBvh& b, const RayCaster& r,
               const MedialBallSettings& st, const Deadline& d)
      : mesh(m), bvh(b), rays(r), s(st), deadline(d), tris(m.triangles()), adj(m),
        diag(std::max(m.bounds().diagonal(), 1e-9)), eps(1e-9 * diag) {}

  // Does another triangle than f have the edge (a, b)?
  bool shares_edge(std::uint32_t f, std::uint32_t a, std::uint32_t b) const {
    for (std::uint32_t j = adj.first[a]; j < adj.first[a + 1]; ++j) {
      const auto g = adj.faces[j];
      if (g == f) continue;
      const auto& t = tris[g];
      if (t[0] == b || t[1] == b || t[2] == b) return true;
    }
    return false;
  }

  // Open surfaces: a ball whose last touch is a boundary edge or corner of the surface rests
  // on the rim of a hole, its centre outside the intended solid (a shallow tray's bottom balls).
  bool on_boundary(const ClosestPoint& cp) const {
    const auto& t = tris[cp.triangle];
    if (cp.feature == TriangleFeature::kEdge) {
      const int k = cp.feature_index;
      return !shares_edge(cp.triangle, t[k], t[(k + 1) % 3]);
    }
    if (cp.feature == TriangleFeature::kVertex) {
      const auto v = t[cp.feature_index];
      for (std::uint32_t j = adj.first[v]; j < adj.first[v + 1]; ++j) {
        const auto g = adj.faces[j];
        for (int k = 0; k < 3; ++k)
          if (tris[g][k] == v && (!shares_edge(g, v, tris[g][(k + 1) % 3]) ||
                                  !shares_edge(g, v, tris[g][(k + 2) % 3])))
            return true;
      }
    }
    return false;
  }

  // Smooth normal at a sample: per triangle corner, the area-weighted mean of the faces around
  // that vertex within 30° of the sample's face (creases stay sharp), interpolated
  // barycentrically. Faceting then no longer tilts the ball (the denoising angle rejects the
  // shrink that the sample's own facet would cause).
  Vec3 smooth_normal(const SurfaceSample& smp) const {
    const auto& t = tris[smp.triangle];
    const Vec3 nf = mesh.face_normal(smp.triangle);
    const auto bary = closest_point_on_triangle(smp.point, mesh.vertex(t[0]), mesh.vertex(t[1]),
                                                mesh.vertex(t[2]))
                          .barycentric;
    Vec3 n = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      Vec3 nk = Vec3::Zero();
      for (std::uint32_t j = adj.first[t[k]]; j < adj.first[t[k] + 1]; ++j) {
        const Vec3& ng = mesh.face_normal(adj.faces[j]);
        if (ng.dot(nf) >= crease) nk += mesh.face_area(adj.faces[j]) * ng;
      }
      if (nk.norm() > 0) n += bary[k] * nk.normalized();
    }
    return n.norm() > 1e-12 ? Vec3(n.normalized()) : nf;
  }

  // The ball at p along the inward direction m, shrunk from the far side (or the diagonal)
  // until no surface point lies clearly inside it. `complete` turns false when the deadline
  // stops it.
  Shrunk shrink(const Vec3& p, const Vec3& m, bool& complete) const {
    Ray ray;
    ray.origin = p;
    ray.dir = m;
    ray.tmin = 1e-5 * diag;
    const auto hit = rays.intersect(ray);
    // The far side along the inward normal bounds the diameter; a hit that is not an exit
    // (the ray grazing a neighbour) gives no bound.
    const bool exit = hit.hit && hit.normal.dot(m) > 0;
    Shrunk b;
    b.r = exit ? 0.5 * hit.t : diag;
    b.q = exit ? hit.point : p;
    // The face at q (open surfaces: the ball must lie on its inner side).
    b.q_tri = exit ? hit.triangle : ClosestPoint::kNoTriangle;
    for (int it = 0; it < s.max_iterations; ++it) {
      if (it > 0 && deadline.expired()) {  // one query can be slow on round parts
        b.ok = false;
        complete = false;
        break;
      }
      const Vec3 c = p + b.r * m;
      // Only a point clearly inside the ball shrinks it (relative 1e-4: faceting round-off).
      const auto cp = bvh.closest_point(c, b.r * (1 - 1e-4));
      if (!cp.found || cp.distance >= b.r * (1 - 1e-4) - eps) break;
      const Vec3 d = cp.point - p;
      const double denom = 2 * m.dot(d);
      if (!(denom > 0)) {
        b.ok = false;
        break;
      }
      const double r_new = d.squaredNorm() / denom;
      if (!(r_new < b.r)) break;
      // Denoising (Ma et al.): a shrink that would make the spokes nearly parallel is caused
      // by surface noise or faceting next to p; keep the previous ball.
      if (s.denoise_angle > 0 && (it > 0 || exit)) {
        const Vec3 cn = p + r_new * m;
        const Vec3 sa = (p - cn).normalized(), sb = (cp.point - cn).normalized();
        if (std::acos(std::clamp(sa.dot(sb), -1.0, 1.0)) < s.denoise_angle) break;
      }
      b.r = r_new;
      b.q = cp.point;
      b.q_tri = cp.triangle;
      b.q_rim = s.open_surface && on_boundary(cp);
      if (b.r < 1e-6 * diag) {
        b.ok = false;
        break;
      }
    }
    return b;
  }

  // Open surfaces: the ball with centre c lies on the inner side of the face at its second
  // touch (the outward face normal points away from the centre) and its centre inside the
  // surface's closure. A ball that never touched a second point (no exit, no shrink) is
  // unbounded: dropped as well.
  bool inside_open_surface(const Shrunk& b, const Vec3& c) const {
    if (b.q_rim || b.q_tri == ClosestPoint::kNoTriangle ||
        !(mesh.face_normal(b.q_tri).dot(b.q - c) > 0))
      return false;
    // The parity of the crossings along the six axis directions, by majority (through a hole
    // a ray crosses nothing). A ball that fell below a missing bottom touches the inner side
    // twice yet sits outside.
    int odd = 0;
    for (int k = 0; k < 6; ++k) {
      Ray ray;
      ray.origin = c;
      ray.dir = Vec3::Zero();
      ray.dir[k / 2] = (k & 1) ? -1.0 : 1.0;
      odd += rays.count_crossings(ray) & 1;
    }
    return odd >= 4;
  }

  // The medial ball of sample p (inward direction m) shrunk to b, with its object angle: the
  // widest angle at the centre between p and a touching point — the point that stopped the
  // shrinking, or the surface straight across from p if it lies within touch_tolerance · r of
  // the ball.
  MedialBall ball(const Vec3& p, const Vec3& m, const Shrunk& sh) const {
    MedialBall b;
    b.center = p + sh.r * m;
    b.radius = sh.r;
    b.touch_a = p;
    b.touch_b = sh.q;
    auto angle_to = [&](const Vec3& x) {
      const Vec3 sa = p - b.center, sb = x - b.center;
      const double na = sa.norm(), nb = sb.norm();
      return (na > 0 && nb > 0) ? std::acos(std::clamp(sa.dot(sb) / (na * nb), -1.0, 1.0)) : 0.0;
    };
    b.object_angle = angle_to(sh.q);
    Ray across;
    across.origin = b.center;
    across.dir = m;  // away from p
    across.tmax = (1 + s.touch_tolerance) * sh.r;
    const auto far = rays.intersect(across);
    if (far.hit && angle_to(far.point) > b.object_angle) {
      b.object_angle = angle_to(far.point);
      b.touch_b = far.point;
    }
    return b;
  }
};

}  // namespace

MedialBalls compute_medial_balls(const TriangleMesh& mesh, const MeshBvh& bvh,
                                 const RayCaster& rays, const MedialBallSettings& s,
                                 std::uint64_t seed, const Deadline& deadline) {
  if (s.samples < 1) throw InputError("medial balls: samples must be at least 1");
  if (s.max_iterations < 1) throw InputError("medial balls: max_iterations must be at least 1");
  MedialBalls out;
  const auto samples = geometry::sample_surface(mesh, static_cast<std::size_t>(s.samples), seed);
  out.sample_spacing = std::sqrt(mesh.total_area() / s.samples);
  const MedialSearch search(mesh, bvh, rays, s, deadline);
  out.balls.reserve(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (deadline.expired()) {
      out.complete = false;
      break;
    }
    const Vec3 p = samples[i].point;
    const Vec3 m =
        s.smooth_normals ? Vec3(-search.smooth_normal(samples[i])) : Vec3(-samples[i].normal);
    const Shrunk sh = search.shrink(p, m, out.complete);
    bool ok = sh.ok;
    if (ok && s.open_surface) ok = search.inside_open_surface(sh, p + sh.r * m);
    if (!ok || !std::isfinite(sh.r)) {
      ++out.rejected;
      continue;
    }
    out.balls.push_back(search.ball(p, m, sh));
  }
  return out;
}

}  // namespace pickplan::geometry
