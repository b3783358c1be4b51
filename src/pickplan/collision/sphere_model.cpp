#include "pickplan/collision/sphere_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <optional>
#include <queue>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/sphere_cache.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"

namespace pickplan::collision {

std::size_t SphereModel::num_spheres() const {
  std::size_t n = 0;
  for (const auto& l : link_spheres) n += l.size();
  return n;
}

std::size_t SphereModel::num_coarse_spheres() const {
  std::size_t n = 0;
  for (const auto& l : link_coarse) n += l.size();
  return n;
}

SphereModel sphere_model_from_robot(const robot::RobotModel& spherized,
                                    const robot::RobotModel& model) {
  SphereModel sm;
  sm.link_spheres.resize(model.links.size());
  for (const auto& link : spherized.links) {
    if (link.collision.empty()) continue;
    const int l = model.find_link(link.name);
    if (l < 0)
      throw InputError(spherized.source.string() + ": link '" + link.name + "' is not in robot '" +
                       model.name + "'; the sphere model must use the robot's link names");
    for (std::size_t g = 0; g < link.collision.size(); ++g) {
      const auto& geo = link.collision[g];
      if (geo.kind != robot::Geometry::Kind::kSphere)
        throw InputError(spherized.source.string() + ": link '" + link.name + "' collision " +
                         std::to_string(g) +
                         " is not a sphere; a spherized URDF holds only <sphere> collisions");
      sm.link_spheres[l].push_back({geo.origin.translation(), geo.radius});
    }
  }
  return sm;
}

SphereModel load_sphere_model(const std::filesystem::path& spherized_urdf,
                              const robot::RobotModel& model) {
  robot::UrdfLoadSettings s;
  s.require_meshes = false;  // spherized files often point at absent visual meshes
  return sphere_model_from_robot(robot::load_urdf(spherized_urdf, s), model);
}

double joint_offset_bound(const robot::RobotModel& model, int j) {
  const robot::Joint& J = model.joints[j];
  double r = J.origin.translation().norm();
  if (J.type == robot::JointType::kPrismatic) {
    const robot::JointDriver d = model.driver(j);
    const robot::Joint* S = d.q >= 0 ? &model.joints[model.q_joints[d.q]] : nullptr;
    const double stroke = S == nullptr ? 0.0
                          : S->has_position_limits
                              ? std::max(std::abs(S->lower), std::abs(S->upper))
                              : std::numeric_limits<double>::infinity();
    r += std::abs(d.gain) * stroke + std::abs(d.offset);
  }
  return r;
}

Sphere enclosing_sphere(std::span<const Sphere> spheres) {
  if (spheres.empty()) return {};
  geometry::Aabb box;
  for (const Sphere& x : spheres) {
    box.extend(x.center - Vec3::Constant(x.radius));
    box.extend(x.center + Vec3::Constant(x.radius));
  }
  const Vec3 c = box.center();
  double r = 0;
  for (const Sphere& x : spheres) r = std::max(r, (x.center - c).norm() + x.radius);
  return {c, r};
}

Sphere bounding_sphere(const std::vector<Vec3>& pts) {
  if (pts.empty()) return {};
  auto radius_at = [&](const Vec3& c) {
    double r2 = 0;
    for (const auto& p : pts) r2 = std::max(r2, (p - c).squaredNorm());
    return std::sqrt(r2);
  };
  geometry::Aabb box;
  for (const auto& p : pts) box.extend(p);
  Vec3 c = box.center();
  Vec3 best = c;
  double best_r = radius_at(c);
  // Bădoiu–Clarkson iterations towards the 1-centre; keep the best centre seen.
  for (int i = 1; i <= 40; ++i) {
    std::size_t far = 0;
    double d2 = -1;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const double e = (pts[k] - c).squaredNorm();
      if (e > d2) d2 = e, far = k;
    }
    c += (pts[far] - c) / (i + 1.0);
    const double r = radius_at(c);
    if (r < best_r) best_r = r, best = c;
  }
  // The radius is the exact maximum distance to `best`; pad against rounding.
  return {best, best_r * (1 + 1e-12) + 1e-9};
}

namespace {

using Triangle = std::array<Vec3, 3>;

void subdivide(const Triangle& t, double max_edge, std::vector<Triangle>& out, int depth = 0) {
  int longest = 0;
  double len = 0;
  for (int e = 0; e < 3; ++e) {
    const double l = (t[(e + 1) % 3] - t[e]).norm();
    if (l > len) len = l, longest = e;
  }
  if (len <= max_edge || depth > 24) {
    out.push_back(t);
    return;
  }
  const Vec3& a = t[longest];
  const Vec3& b = t[(longest + 1) % 3];
  const Vec3& c = t[(longest + 2) % 3];
  const Vec3 m = 0.5 * (a + b);
  subdivide({a, m, c}, max_edge, out, depth + 1);
  subdivide({m, b, c}, max_edge, out, depth + 1);
}

void cluster(std::vector<Triangle>& tris, std::size_t begin, std::size_t end, double max_radius,
             std::vector<Sphere>& out) {
  std::vector<Vec3> pts;
  pts.reserve(3 * (end - begin));
  for (std::size_t i = begin; i < end; ++i) pts.insert(pts.end(), tris[i].begin(), tris[i].end());
  const Sphere s = bounding_sphere(pts);
  if (s.radius <= max_radius || end - begin == 1) {
    out.push_back(s);
    return;
  }
  geometry::Aabb box;
  for (std::size_t i = begin; i < end; ++i) box.extend((tris[i][0] + tris[i][1] + tris[i][2]) / 3);
  int axis = 0;
  box.extent().maxCoeff(&axis);
  const std::size_t mid = begin + (end - begin) / 2;
  std::nth_element(tris.begin() + begin, tris.begin() + mid, tris.begin() + end,
                   [axis](const Triangle& x, const Triangle& y) {
                     return x[0][axis] + x[1][axis] + x[2][axis] <
                            y[0][axis] + y[1][axis] + y[2][axis];
                   });
  cluster(tris, begin, mid, max_radius, out);
  cluster(tris, mid, end, max_radius, out);
}

// Cells of a grid over the box [-h, h] (local frame) with cells no bigger than 2·max_radius
// across their diagonal; `keep` decides whether a cell (lo, hi) meets the solid.
template <typename Keep>
void grid_cover(const Vec3& h, double max_radius, const Pose& pose, Keep keep,
                std::vector<Sphere>& out) {
  const double cell = 2 * max_radius / std::sqrt(3.0);
  std::array<int, 3> n{};
  for (int k = 0; k < 3; ++k) n[k] = std::max(1, static_cast<int>(std::ceil(2 * h[k] / cell)));
  const Vec3 step(2 * h.x() / n[0], 2 * h.y() / n[1], 2 * h.z() / n[2]);
  const double r = 0.5 * step.norm() * (1 + 1e-12) + 1e-9;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const Vec3 lo = -h + Vec3(i * step.x(), j * step.y(), k * step.z());
        const Vec3 hi = lo + step;
        if (!keep(lo, hi)) continue;
        out.push_back({pose * Vec3(0.5 * (lo + hi)), r});
      }
}

// A cylinder of radius R along z, z in [-L/2, L/2], covered by balls on its axis: n equal
// slabs of height s = L / n, each inside the ball at its centre of radius sqrt(R² + s²/4), with
// n the smallest count for which that radius is at most R + eps (the lateral overshoot); the
// balls reach at most sqrt(R² + s²/4) - s/2 past the end faces.
void axis_chain(double R, double L, double eps, const Pose& pose, std::vector<Sphere>& out) {
  const double half_slab = std::sqrt(std::max(0.0, (R + eps) * (R + eps) - R * R));
  const int n = std::max(1, static_cast<int>(std::ceil(L / (2 * half_slab))));
  const double step = L / n;
  const double r = std::sqrt(R * R + 0.25 * step * step) * (1 + 1e-12) + 1e-9;
  for (int i = 0; i < n; ++i) out.push_back({pose * Vec3(0, 0, -0.5 * L + (i + 0.5) * step), r});
}

// A box of half sizes h covered by one layer of cells across its thinnest size 2c: the two
// larger sizes cut into n_i equal parts, each cell inside its circumscribed ball, n_i the
// fewest for which the ball reaches at most eps past the two large faces (radius ≤ c + eps;
// past the narrow side faces it reaches radius − the cell's half size there).
void box_layer(const Vec3& h, double eps, const Pose& pose, std::vector<Sphere>& out) {
  int thin = 0;
  h.minCoeff(&thin);
  const double c = h[thin];
  const double lim = std::sqrt(std::max(0.0, ((c + eps) * (c + eps) - c * c) / 2));
  std::array<int, 3> n{1, 1, 1};
  for (int k = 0; k < 3; ++k)
    if (k != thin) n[k] = std::max(1, static_cast<int>(std::ceil(h[k] / std::max(lim, 1e-12))));
  const Vec3 step(2 * h.x() / n[0], 2 * h.y() / n[1], 2 * h.z() / n[2]);
  const double r = 0.5 * step.norm() * (1 + 1e-12) + 1e-9;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k)
        out.push_back({pose * Vec3(-h + Vec3((i + 0.5) * step.x(), (j + 0.5) * step.y(),
                                             (k + 0.5) * step.z())),
                       r});
}

// Does the square [lo, hi] (x, y) meet the disc of radius R at the origin?
bool square_meets_disc(const Vec3& lo, const Vec3& hi, double R) {
  const double x = std::clamp(0.0, lo.x(), hi.x()), y = std::clamp(0.0, lo.y(), hi.y());
  return x * x + y * y <= R * R;
}

// Surface pieces of a mesh (its triangles cut to edges of at most piece_edge), each with the
// outward normal of its face.
void surface_pieces(const geometry::TriangleMesh& mesh, double piece_edge,
                    std::vector<Triangle>& pieces, std::vector<Vec3>& piece_normal) {
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    subdivide({mesh.corner(f, 0), mesh.corner(f, 1), mesh.corner(f, 2)}, piece_edge, pieces);
    piece_normal.resize(pieces.size(), mesh.face_normal(f));
  }
}

// The pieces as a triangle mesh of their own (a BVH over it finds those near a ball).
geometry::TriangleMesh piece_mesh(const std::vector<Triangle>& pieces) {
  std::vector<Vec3> pv;
  std::vector<geometry::Tri> pf;
  pv.reserve(3 * pieces.size());
  pf.reserve(pieces.size());
  for (const Triangle& piece : pieces) {
    const auto b = static_cast<std::uint32_t>(pv.size());
    pv.insert(pv.end(), piece.begin(), piece.end());
    pf.push_back({b, b + 1, b + 2});
  }
  return geometry::TriangleMesh(std::move(pv), std::move(pf));
}

// Candidate centres: under the centroid of each piece (at most ~800 origins), at the medial
// depth and halves of it down to ε/2 (thin walls: the medial depth only), with their exact
// distance to the surface as radius.
std::vector<Sphere> candidate_centres(const geometry::TriangleMesh& mesh,
                                      const geometry::MeshBvh& bvh,
                                      const std::vector<Triangle>& pieces,
                                      const std::vector<Vec3>& piece_normal, double eps_min) {
  std::vector<Sphere> centres;
  const std::size_t np = pieces.size();
  const std::size_t stride = std::max<std::size_t>(1, np / 800);
  const double max_depth = mesh.bounds().diagonal();
  for (std::size_t i = 0; i < np; i += stride) {
    const Vec3 p = (pieces[i][0] + pieces[i][1] + pieces[i][2]) / 3;
    const Vec3 n = piece_normal[i];
    auto dist = [&](double t) { return bvh.closest_point(p - t * n).distance; };
    // The medial depth under p (the shrinking ball): the largest t whose point is still
    // t from the surface (within 2 %), by doubling then bisection.
    double lo = 0, hi = 0.05 * eps_min;
    while (hi < max_depth && dist(hi) >= 0.98 * hi) lo = hi, hi *= 2;
    for (int it = 0; it < 5 && lo > 0; ++it) {
      const double mid = 0.5 * (lo + hi);
      (dist(mid) >= 0.98 * mid ? lo : hi) = mid;
    }
    if (lo <= 0) continue;
    if (bvh.winding_number(p - lo * n) < 0.25) continue;  // not inside the solid (0.25: open seams)
    for (double t = lo; t >= std::min(lo, 0.5 * eps_min); t *= 0.5)
      centres.push_back({p - t * n, dist(t)});
  }
  return centres;
}

// Balls that may serve an overshoot: candidate centres grown by it, each with the pieces it
// holds whole (ball k holds flat[begin[k], begin[k + 1])); balls holding none are left out.
struct CandidateBalls {
  std::vector<Sphere> balls;
  std::vector<std::uint32_t> flat;  // coverage lists, concatenated
  std::vector<std::size_t> begin;
};

void candidate_balls(const std::vector<Sphere>& centres, double e, double eps_min,
                     const std::vector<Triangle>& pieces, const geometry::MeshBvh& piece_bvh,
                     CandidateBalls& out) {
  out.balls.clear();
  out.flat.clear();
  out.begin.assign(1, 0);
  // Larger overshoots need few balls: a subset of the centres serves (coverage lists of big
  // balls are long, and computing them is most of the work).
  const std::size_t step =
      e > 2 * eps_min ? std::max<std::size_t>(1, centres.size() / 400) : std::size_t{1};
  for (std::size_t ci = 0; ci < centres.size(); ci += step) {
    const Sphere& c = centres[ci];
    const double R = c.radius + e, r2 = R * R;
    geometry::Aabb box;
    box.extend(c.center - Vec3::Constant(R));
    box.extend(c.center + Vec3::Constant(R));
    const std::size_t before = out.flat.size();
    piece_bvh.for_each_overlap(box, [&](std::uint32_t k) {
      const Triangle& T = pieces[k];
      if ((T[0] - c.center).squaredNorm() <= r2 && (T[1] - c.center).squaredNorm() <= r2 &&
          (T[2] - c.center).squaredNorm() <= r2)
        out.flat.push_back(k);
    });
    if (out.flat.size() > before) {
      out.balls.push_back({c.center, R});
      out.begin.push_back(out.flat.size());
    }
  }
}

// Greedy set cover of the pieces by the candidate balls, with lazy gains (gains only shrink):
// the chosen balls, and per piece the index of the chosen ball that holds it (-1: none).
std::vector<Sphere> greedy_cover(const CandidateBalls& cb, std::size_t np,
                                 std::vector<int>& owner) {
  std::vector<char> covered(np, 0);
  owner.assign(np, -1);
  std::priority_queue<std::pair<std::size_t, std::size_t>> heap;  // (gain, ball)
  for (std::size_t k = 0; k < cb.balls.size(); ++k)
    heap.push({cb.begin[k + 1] - cb.begin[k], k});
  std::vector<Sphere> chosen;
  while (!heap.empty()) {
    const auto [gain, k] = heap.top();
    heap.pop();
    std::size_t now = 0;
    for (std::size_t j = cb.begin[k]; j < cb.begin[k + 1]; ++j) now += !covered[cb.flat[j]];
    if (now == 0) continue;
    if (now < gain) {
      heap.push({now, k});
      continue;
    }
    for (std::size_t j = cb.begin[k]; j < cb.begin[k + 1]; ++j)
      if (!covered[cb.flat[j]])
        covered[cb.flat[j]] = 1, owner[cb.flat[j]] = static_cast<int>(chosen.size());
    chosen.push_back(cb.balls[k]);
  }
  return chosen;
}

// One inner cover with overshoot e: the greedy cover's balls shrunk to the pieces they hold,
// then bounding spheres of the pieces no interior ball holds (thin fins, sharp tips). `cb`:
// scratch shared by the covers of one shape.
void inner_cover(const std::vector<Sphere>& centres, double e, double eps_min,
                 const std::vector<Triangle>& pieces, const geometry::MeshBvh& piece_bvh,
                 CandidateBalls& cb, std::vector<Sphere>& cover) {
  const std::size_t np = pieces.size();
  candidate_balls(centres, e, eps_min, pieces, piece_bvh, cb);
  std::vector<int> owner;
  const std::vector<Sphere> chosen = greedy_cover(cb, np, owner);
  std::vector<double> need(chosen.size(), 0);
  for (std::size_t i = 0; i < np; ++i)
    if (owner[i] >= 0)
      for (const Vec3& v : pieces[i])
        need[owner[i]] = std::max(need[owner[i]], (v - chosen[owner[i]].center).squaredNorm());
  for (std::size_t k = 0; k < chosen.size(); ++k)
    cover.push_back({chosen[k].center, std::sqrt(need[k]) * (1 + 1e-12) + 1e-9});
  std::vector<Triangle> rest;
  for (std::size_t i = 0; i < np; ++i)
    if (owner[i] < 0) rest.push_back(pieces[i]);
  if (!rest.empty()) cluster(rest, 0, rest.size(), 2 * e, cover);
}

// Inner covers of a mesh shape (in the frame its pose is given in; see cover_shape), one per
// overshoot in `eps` (the candidate centres are found once and serve every overshoot). Returns
// false (and adds nothing) when the mesh encloses no volume, so the caller falls back to the
// cluster cover.
bool inner_covers(const Shape& shape, double piece_edge, const std::vector<double>& eps,
                  std::vector<std::vector<Sphere>>& out);

constexpr std::size_t kCachedCoverMinTriangles = 5000;

// The cache file of a mesh's inner cover in its own frame (empty: not cached: small meshes,
// no cache folder).
std::filesystem::path mesh_cover_file(const Shape& shape, const SphereCoverSettings& s) {
  if (shape.mesh->num_triangles() < kCachedCoverMinTriangles) return {};
  return mesh_cover_path(*shape.mesh, s);
}

bool inner_covers(const Shape& shape, double piece_edge, const std::vector<double>& eps,
                  std::vector<std::vector<Sphere>>& out) {
  std::vector<Vec3> verts;
  verts.reserve(shape.mesh->num_vertices());
  for (const Vec3& v : shape.mesh->vertices()) verts.push_back(shape.pose * v);
  const geometry::TriangleMesh mesh(std::move(verts), shape.mesh->triangles());
  if (mesh.num_triangles() < 4 || !(mesh.total_area() > 0) || eps.empty()) return false;
  const geometry::MeshBvh bvh(mesh);
  const double eps_min = *std::min_element(eps.begin(), eps.end());
  std::vector<Triangle> pieces;
  std::vector<Vec3> piece_normal;
  surface_pieces(mesh, piece_edge, pieces, piece_normal);
  const geometry::TriangleMesh pieces_mesh = piece_mesh(pieces);
  const geometry::MeshBvh piece_bvh(pieces_mesh);
  const std::vector<Sphere> centres = candidate_centres(mesh, bvh, pieces, piece_normal, eps_min);
  if (centres.empty()) return false;
  CandidateBalls cb;
  for (const double e : eps)
    inner_cover(centres, e, eps_min, pieces, piece_bvh, cb, out.emplace_back());
  return true;
}

}  // namespace

double max_cover_overshoot(const geometry::TriangleMesh& mesh, const std::vector<Sphere>& spheres,
                           int samples_per_sphere) {
  const geometry::MeshBvh bvh(mesh);
  double worst = 0;
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (const Sphere& s : spheres)
    for (int k = 0; k < samples_per_sphere; ++k) {
      // Fibonacci points on the sphere.
      const double z = 1 - (2 * k + 1.0) / samples_per_sphere;
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      const Vec3 u(r * std::cos(golden * k), r * std::sin(golden * k), z);
      const Vec3 x = s.center + s.radius * u;
      worst = std::max(worst, bvh.signed_distance(x));
    }
  return worst;
}

std::vector<Sphere> cover_shape(const Shape& shape, const SphereCoverSettings& settings) {
  if (!(settings.max_radius > 0) || !(settings.max_edge > 0))
    throw InputError("SphereCoverSettings: max_radius and max_edge must be positive");
  if (!(settings.max_overshoot >= 0) || !(settings.piece_edge > 0))
    throw InputError(
        "SphereCoverSettings: max_overshoot must be >= 0 (0: surface clusters) and piece_edge "
        "positive");
  std::vector<Sphere> out;
  const Pose& P = shape.pose;
  switch (shape.kind) {
    case Shape::Kind::kSphere:
      out.push_back({P.translation(), shape.radius});
      break;
    case Shape::Kind::kBox:
      if (settings.max_overshoot > 0) {
        box_layer(0.5 * shape.size, settings.max_overshoot, P, out);
        break;
      }
      grid_cover(
          0.5 * shape.size, settings.max_radius, P, [](const Vec3&, const Vec3&) { return true; },
          out);
      break;
    case Shape::Kind::kCylinder: {
      const double R = shape.radius;
      if (settings.max_overshoot > 0) {
        axis_chain(R, shape.length, settings.max_overshoot, P, out);
        break;
      }
      grid_cover(
          Vec3(R, R, 0.5 * shape.length), settings.max_radius, P,
          [R](const Vec3& lo, const Vec3& hi) { return square_meets_disc(lo, hi, R); }, out);
      break;
    }
    case Shape::Kind::kCapsule: {
      const double R = shape.radius;
      if (settings.max_overshoot > 0) {
        axis_chain(R, shape.length, settings.max_overshoot, P, out);
        out.push_back({P * Vec3(0, 0, 0.5 * shape.length), R});
        out.push_back({P * Vec3(0, 0, -0.5 * shape.length), R});
        break;
      }
      grid_cover(
          Vec3(R, R, 0.5 * shape.length), settings.max_radius, P,
          [R](const Vec3& lo, const Vec3& hi) { return square_meets_disc(lo, hi, R); }, out);
      out.push_back({P * Vec3(0, 0, 0.5 * shape.length), R});
      out.push_back({P * Vec3(0, 0, -0.5 * shape.length), R});
      break;
    }
    case Shape::Kind::kMesh: {
      const auto& m = *shape.mesh;
      if (settings.max_overshoot > 0) {
        // A large mesh's inner cover takes seconds (a part in a pick scene): made in the
        // mesh's own frame, kept in the disk cache under the mesh and the settings, and moved
        // to the shape's pose (a rigid motion keeps it a cover).
        const std::filesystem::path file = mesh_cover_file(shape, settings);
        if (!file.empty()) {
          std::optional<std::vector<Sphere>> local = read_mesh_cover(file);
          if (!local) {
            std::vector<std::vector<Sphere>> covers;
            const Shape at_origin = Shape::triangle_mesh(shape.mesh);
            if (inner_covers(at_origin, settings.piece_edge, {settings.max_overshoot}, covers)) {
              local = std::move(covers[0]);
              save_mesh_cover(*local, file);
            }
          }
          if (local) {
            for (const Sphere& s : *local) out.push_back({P * s.center, s.radius});
            break;
          }
        }
        std::vector<std::vector<Sphere>> covers;
        if (file.empty() &&
            inner_covers(shape, settings.piece_edge, {settings.max_overshoot}, covers)) {
          out.insert(out.end(), covers[0].begin(), covers[0].end());
          break;
        }
      }
      std::vector<Triangle> tris;
      for (std::size_t f = 0; f < m.num_triangles(); ++f)
        subdivide({P * m.corner(f, 0), P * m.corner(f, 1), P * m.corner(f, 2)}, settings.max_edge,
                  tris);
      if (!tris.empty()) cluster(tris, 0, tris.size(), settings.max_radius, out);
      break;
    }
  }
  return out;
}

namespace {

// Joints from `link` up to the root, nearest first.
std::vector<int> chain_to_root(const robot::RobotModel& m, int link) {
  std::vector<int> out;
  for (const int j : robot::joints_to_root(m, link)) out.push_back(j);
  return out;
}

// Upper bound of the distance from the child-link origin of path joint `k` (index in the
// chain from the body up) to any point of the body: offsets of the joints below it plus the
// body's reach from its own origin.
double chain_reach(const robot::RobotModel& m, const std::vector<int>& chain, std::size_t k,
                   double body_reach) {
  double r = body_reach;
  for (std::size_t i = 0; i < k; ++i) r += joint_offset_bound(m, chain[i]);
  return r;
}

double cover_reach(const SphereModel& sm, int link) {
  double r = 0;
  for (const auto* list : {&sm.link_spheres, &sm.link_coarse})
    if (static_cast<std::size_t>(link) < list->size())
      for (const Sphere& s : (*list)[link]) r = std::max(r, s.center.norm() + s.radius);
  return r;
}

// Sphere sets a (pose Ta) and b (pose Tb) compared with `gap`: 1 when every pair keeps more
// than gap apart, -1 when some pair overlaps by more than gap (so it overlaps throughout a
// cell whose motion bound is gap), else 0. Spheres of a far from b's bounding sphere (in b's
// frame) are skipped.
int compare_covers(const std::vector<Sphere>& a, const Pose& Ta, const std::vector<Sphere>& b,
                   const Pose& Tb, const Sphere& b_bound, double gap) {
  const Pose T = Tb.inverse() * Ta;  // a's frame → b's frame
  int verdict = 1;
  for (const Sphere& s : a) {
    const Vec3 c = T * s.center;
    const double cut = verdict == 1 ? gap : -gap;
    if ((c - b_bound.center).norm() - s.radius - b_bound.radius > cut) continue;
    for (const Sphere& u : b) {
      const double g = (c - u.center).norm() - s.radius - u.radius;
      if (g < -gap) return -1;
      if (g <= gap) verdict = 0;
    }
  }
  return verdict;
}

}  // namespace

bool pair_table_free(const PairTable& t, std::span<const double> q) {
  const int n = 1 << t.bits;
  std::size_t idx = 0;
  for (std::size_t i = 0; i < t.q.size(); ++i) {
    const double u = (q[t.q[i]] - t.lo[i]) / (t.hi[i] - t.lo[i]) * n;
    if (!(u >= 0 && u <= n)) return false;  // a cell holds its closed box: q = upper is in
    idx += std::min(static_cast<std::size_t>(u), static_cast<std::size_t>(n - 1)) << (i * t.bits);
  }
  return (t.free[idx >> 6] >> (idx & 63)) & 1;
}

bool pair_table_free_along(const PairTable& t, std::span<const double> a,
                           std::span<const double> b) {
  const int n = 1 << t.bits;
  const int dims = static_cast<int>(t.q.size());
  double ua[3], du[3], span = 0;
  for (int i = 0; i < dims; ++i) {
    const double scale = n / (t.hi[i] - t.lo[i]);
    ua[i] = (a[t.q[i]] - t.lo[i]) * scale;
    du[i] = (b[t.q[i]] - t.lo[i]) * scale - ua[i];
    span = std::max(span, std::abs(du[i]));
  }
  // Pieces at most one cell long in every axis: each lies in the box of its ends, which
  // meets at most two cells per axis (three where an end lies on a cell boundary, widened a
  // little against rounding); every cell of every box must be certified.
  const int pieces = std::max(1, static_cast<int>(std::ceil(span)));
  constexpr double kWiden = 1e-6;  // cells
  for (int p = 0; p < pieces; ++p) {
    int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (int i = 0; i < dims; ++i) {
      const double u0 = ua[i] + du[i] * p / pieces, u1 = ua[i] + du[i] * (p + 1) / pieces;
      const double from = std::min(u0, u1) - kWiden, to = std::max(u0, u1) + kWiden;
      if (from < -2 * kWiden || to > n + 2 * kWiden) return false;  // leaves the table's range
      lo[i] = std::clamp(static_cast<int>(std::floor(from)), 0, n - 1);
      hi[i] = std::clamp(static_cast<int>(std::floor(to)), 0, n - 1);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const std::size_t idx = static_cast<std::size_t>(x) |
                                  (static_cast<std::size_t>(y) << t.bits) |
                                  (static_cast<std::size_t>(z) << (2 * t.bits));
          if (!((t.free[idx >> 6] >> (idx & 63)) & 1)) return false;
        }
  }
  return true;
}

MotionBound motion_bound(const robot::RobotModel& model, int link, double reach, int other,
                         double other_reach) {
  // The joints that move the point (against the world: every joint up to the root; against
  // link `other`: the chains of both links up to their common ancestor).
  const std::vector<int> ca = chain_to_root(model, link);
  const std::vector<int> cb = other >= 0 ? chain_to_root(model, other) : std::vector<int>{};
  std::size_t na = ca.size(), nb = cb.size();
  if (other >= 0)
    while (na > 0 && nb > 0 && ca[na - 1] == cb[nb - 1]) --na, --nb;
  MotionBound out;
  const double reaches[2] = {reach, other_reach};
  for (int side = 0; side < 2; ++side) {
    const std::vector<int>& chain = side == 0 ? ca : cb;
    const std::size_t n = side == 0 ? na : nb;
    for (std::size_t k = 0; k < n; ++k) {
      const int j = chain[k];
      const robot::Joint& J = model.joints[j];
      if (J.type == robot::JointType::kFixed) continue;
      const robot::JointDriver d = model.driver(j);
      if (d.q < 0) continue;
      const double mul = d.gain;
      const double r = J.type == robot::JointType::kPrismatic
                           ? 1.0
                           : chain_reach(model, chain, k, reaches[side]);
      const auto it = std::find(out.q.begin(), out.q.end(), d.q);
      if (it == out.q.end()) {
        out.q.push_back(d.q);
        out.coef.push_back(std::abs(mul) * r);
      } else {
        out.coef[it - out.q.begin()] += std::abs(mul) * r;
      }
    }
  }
  return out;
}

namespace {

// The exact-geometry bodies of links la and lb in `exact` (nullptr where a link has none).
std::pair<const Body*, const Body*> exact_bodies(const RobotBodies& exact, int la, int lb) {
  const Body* body_a = nullptr;
  const Body* body_b = nullptr;
  for (const Body& b : exact.bodies)
    if (b.attached < 0) {
      if (b.link == la) body_a = &b;
      if (b.link == lb) body_b = &b;
    }
  return {body_a, body_b};
}

// A table over the joints `qs` (each with position limits, lower < upper): their ranges and
// an empty bit grid, or nothing when some joint lacks a range or there are none or too many.
std::optional<PairTable> empty_pair_table(const robot::RobotModel& model, int la, int lb,
                                          const std::vector<int>& qs,
                                          const PairTableSettings& st) {
  bool ok = true;
  for (int q : qs) {
    const robot::Joint& S = model.joints[model.q_joints[q]];
    ok = ok && S.has_position_limits && S.upper > S.lower;
  }
  if (!ok || qs.empty() || static_cast<int>(qs.size()) > st.max_joints) return std::nullopt;
  const int dims = static_cast<int>(qs.size());
  PairTable t;
  t.link_a = la, t.link_b = lb;
  t.q = qs;
  for (int q : qs) {
    const robot::Joint& S = model.joints[model.q_joints[q]];
    t.lo.push_back(S.lower);
    t.hi.push_back(S.upper);
  }
  t.bits = dims == 3 ? st.bits_3d : st.bits_2d;
  const std::size_t cells = std::size_t{1} << (t.bits * dims);
  t.free.assign((cells + 63) / 64, 0);
  return t;
}

// The middle of every joint's range (zero for joints without limits).
std::vector<double> mid_range_configuration(const robot::RobotModel& model) {
  std::vector<double> q0(model.dof(), 0.0);
  for (int i = 0; i < model.dof(); ++i) {
    const robot::Joint& J = model.joints[model.q_joints[i]];
    if (J.has_position_limits) q0[i] = 0.5 * (J.lower + J.upper);
  }
  return q0;
}

// Fills one pair table by depth-first refinement of cell blocks: a block whose centre
// configuration keeps the two links' covers (or exact bodies) apart by more than the block's
// motion bound is certified free in every finest cell; others are split down to single cells.
struct PairTableFill {
  // A block of cells: its level, and its integer corner in finest cells.
  struct Block {
    int level;
    int c[3];
  };

  const SphereModel& sm;
  const robot::RobotModel& model;
  const PairTableSettings& st;
  const int la, lb;
  const std::vector<double>& rho;  // motion bound per table joint
  PairTable& t;
  const int dims, n;
  std::vector<double> q0;  // the configuration (the pair does not depend on the others)
  robot::RobotData data;
  const bool coarse;
  const Sphere bound_b, bound_b_coarse;
  std::unique_ptr<BodyPairDistance> distance;
  std::size_t certified = 0;
  std::vector<Block> stack{{0, {0, 0, 0}}};

  PairTableFill(const SphereModel& sm_, const robot::RobotModel& model_,
                const PairTableSettings& st_, const std::vector<double>& rho_, PairTable& t_,
                const Body* body_a, const Body* body_b)
      : sm(sm_), model(model_), st(st_), la(t_.link_a), lb(t_.link_b), rho(rho_), t(t_),
        dims(static_cast<int>(t_.q.size())), n(1 << t_.bits),
        q0(mid_range_configuration(model_)), data(model_),
        coarse(!sm_.link_coarse.empty() && !sm_.link_coarse[la].empty() &&
               !sm_.link_coarse[lb].empty()),
        bound_b(enclosing_sphere(sm_.link_spheres[lb])),
        bound_b_coarse(coarse ? enclosing_sphere(sm_.link_coarse[lb]) : Sphere{}) {
    if (body_a && dims <= st.exact_max_joints)
      distance = std::make_unique<BodyPairDistance>(*body_a, *body_b);
    t.exact = distance != nullptr;
  }

  // Refines blocks until none is left or a budget (evaluations, wall clock, stop) ends it.
  void run() {
    const Deadline deadline(st.max_seconds);
    while (!stack.empty() && t.evaluations < st.max_evaluations && !deadline.expired() &&
           !st.stop.expired()) {
      const Block b = stack.back();
      stack.pop_back();
      visit(b);
    }
  }

  void visit(const Block& b) {
    const int size = n >> b.level;  // finest cells per axis in this block
    double slack = 0;
    for (int i = 0; i < dims; ++i) {
      const double step = (t.hi[i] - t.lo[i]) / n;
      q0[t.q[i]] = t.lo[i] + (b.c[i] + 0.5 * size) * step;
      slack += rho[i] * 0.5 * size * step;
    }
    robot::forward_kinematics(model, data, q0);
    bool touching = false;
    const int verdict = compare(data.link_poses[la], data.link_poses[lb], slack, touching);
    if (verdict == 1) {
      certify(b, size);
      return;
    }
    // Finest; covers overlapping throughout (cover tables); touching at the centre of a
    // small block (exact tables: left colliding).
    if (size == 1 || (!distance && verdict < 0) || (touching && size <= (1 << st.stop_levels)))
      return;
    const int half = size / 2;
    for (int k = 0; k < (1 << dims); ++k) {
      Block c{b.level + 1, {b.c[0], b.c[1], b.c[2]}};
      for (int i = 0; i < dims; ++i)
        if (k >> i & 1) c.c[i] += half;
      stack.push_back(c);
    }
  }

  // 1: apart by more than `slack` (coarse covers, fine covers, then the exact distance); -1:
  // the fine covers overlap by more; else 0. `touching`: the exact bodies meet.
  int compare(const Pose& Ta, const Pose& Tb, double slack, bool& touching) {
    int verdict = 0;
    if (coarse) {
      verdict = compare_covers(sm.link_coarse[la], Ta, sm.link_coarse[lb], Tb, bound_b_coarse,
                               slack) == 1;
      ++t.evaluations;
    }
    if (verdict != 1) {
      verdict = compare_covers(sm.link_spheres[la], Ta, sm.link_spheres[lb], Tb, bound_b, slack);
      ++t.evaluations;
    }
    if (verdict != 1 && distance) {
      const double dist = (*distance)(Ta, Tb);
      ++t.evaluations;
      if (dist > slack) verdict = 1;
      touching = dist <= 0;
    }
    return verdict;
  }

  // Every finest cell of the block certified free.
  void certify(const Block& b, int size) {
    const int z1 = dims > 2 ? size : 1, y1 = dims > 1 ? size : 1;
    for (int z = 0; z < z1; ++z)
      for (int y = 0; y < y1; ++y)
        for (int x = 0; x < size; ++x) {
          std::size_t idx = static_cast<std::size_t>(b.c[0] + x);
          if (dims > 1) idx += static_cast<std::size_t>(b.c[1] + y) << t.bits;
          if (dims > 2) idx += static_cast<std::size_t>(b.c[2] + z) << (2 * t.bits);
          t.free[idx >> 6] |= std::uint64_t{1} << (idx & 63);
        }
    certified += static_cast<std::size_t>(size) * y1 * z1;
  }
};

}  // namespace

void add_pair_tables(SphereModel& sm, const robot::RobotModel& model,
                     const std::vector<std::pair<int, int>>& link_pairs,
                     const PairTableSettings& st, const RobotBodies* exact) {
  if (sm.link_spheres.size() != model.links.size())
    throw InputError("add_pair_tables: the sphere model is not made for robot '" + model.name +
                     "'");
  for (const auto& [la, lb] : link_pairs) {
    if (la < 0 || lb < 0 || la >= static_cast<int>(model.links.size()) ||
        lb >= static_cast<int>(model.links.size()) || la == lb)
      throw InputError("add_pair_tables: bad link pair");
    if (sm.link_spheres[la].empty() || sm.link_spheres[lb].empty()) continue;
    const auto [body_a, body_b] =
        exact ? exact_bodies(*exact, la, lb) : std::pair<const Body*, const Body*>{};
    if (exact && (!body_a || !body_b)) continue;
    const MotionBound bound = motion_bound(model, la, cover_reach(sm, la), lb, cover_reach(sm, lb));
    std::optional<PairTable> table = empty_pair_table(model, la, lb, bound.q, st);
    if (!table) continue;
    PairTable& t = *table;
    PairTableFill fill(sm, model, st, bound.coef, t, body_a, body_b);
    fill.run();
    // A table its budget cut short leaves blocks open: no longer exact, those cells go on to
    // the (conservative) sphere test instead of counting as colliding.
    if (!fill.stack.empty()) t.exact = false;
    t.wall_clock_cut = !fill.stack.empty() && t.evaluations < st.max_evaluations;
    const std::size_t cells = std::size_t{1} << (t.bits * fill.dims);
    t.certified = static_cast<double>(fill.certified) / static_cast<double>(cells);
    std::erase_if(sm.pair_tables, [&](const PairTable& x) {
      return (x.link_a == la && x.link_b == lb) || (x.link_a == lb && x.link_b == la);
    });
    sm.pair_tables.push_back(std::move(t));
  }
}

SphereModel generate_sphere_model(const robot::RobotModel& model, const RobotBodies& links,
                                  const SphereCoverSettings& settings, bool pair_tables) {
  SphereModel sm;
  sm.link_spheres.resize(model.links.size());
  SphereCoverSettings coarse = settings;
  coarse.max_overshoot = settings.coarse_overshoot;
  const bool two = settings.coarse_overshoot > 0;
  if (two) sm.link_coarse.resize(model.links.size());
  auto append = [](std::vector<Sphere>& to, const std::vector<Sphere>& from) {
    to.insert(to.end(), from.begin(), from.end());
  };
  for (const Body& b : links.bodies) {
    if (b.attached >= 0) continue;
    for (const Shape& s : b.shapes) {
      // Closed meshes: both inner covers from one search for candidate centres.
      std::vector<std::vector<Sphere>> covers;
      if (s.kind == Shape::Kind::kMesh && settings.max_overshoot > 0 && two &&
          !inner_covers(s, settings.piece_edge, {settings.max_overshoot, settings.coarse_overshoot},
                        covers))
        covers.clear();
      if (covers.size() == 2) {
        append(sm.link_spheres[b.link], covers[0]);
        append(sm.link_coarse[b.link], covers[1]);
        continue;
      }
      append(sm.link_spheres[b.link], cover_shape(s, settings));
      if (two) append(sm.link_coarse[b.link], cover_shape(s, coarse));
    }
  }
  if (pair_tables) {
    std::vector<std::pair<int, int>> pairs;
    for (const auto& [i, j] : links.self_pairs)
      if (links.bodies[i].attached < 0 && links.bodies[j].attached < 0)
        pairs.emplace_back(links.bodies[i].link, links.bodies[j].link);
    add_pair_tables(sm, model, pairs, {}, &links);
  }
  return sm;
}

}  // namespace pickplan::collision
