#include "pickplan/collision/sphere_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "pickplan/core/error.hpp"

namespace pickplan::collision {

std::size_t SphereModel::num_spheres() const {
  std::size_t n = 0;
  for (const auto& l : link_spheres) n += l.size();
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

// Does the square [lo, hi] (x, y) meet the disc of radius R at the origin?
bool square_meets_disc(const Vec3& lo, const Vec3& hi, double R) {
  const double x = std::clamp(0.0, lo.x(), hi.x()), y = std::clamp(0.0, lo.y(), hi.y());
  return x * x + y * y <= R * R;
}

}  // namespace

std::vector<Sphere> cover_shape(const Shape& shape, const SphereCoverSettings& settings) {
  if (!(settings.max_radius > 0) || !(settings.max_edge > 0))
    throw InputError("SphereCoverSettings: max_radius and max_edge must be positive");
  std::vector<Sphere> out;
  const Pose& P = shape.pose;
  switch (shape.kind) {
    case Shape::Kind::kSphere:
      out.push_back({P.translation(), shape.radius});
      break;
    case Shape::Kind::kBox:
      grid_cover(
          0.5 * shape.size, settings.max_radius, P, [](const Vec3&, const Vec3&) { return true; },
          out);
      break;
    case Shape::Kind::kCylinder: {
      const double R = shape.radius;
      grid_cover(
          Vec3(R, R, 0.5 * shape.length), settings.max_radius, P,
          [R](const Vec3& lo, const Vec3& hi) { return square_meets_disc(lo, hi, R); }, out);
      break;
    }
    case Shape::Kind::kCapsule: {
      const double R = shape.radius;
      grid_cover(
          Vec3(R, R, 0.5 * shape.length), settings.max_radius, P,
          [R](const Vec3& lo, const Vec3& hi) { return square_meets_disc(lo, hi, R); }, out);
      out.push_back({P * Vec3(0, 0, 0.5 * shape.length), R});
      out.push_back({P * Vec3(0, 0, -0.5 * shape.length), R});
      break;
    }
    case Shape::Kind::kMesh: {
      std::vector<Triangle> tris;
      const auto& m = *shape.mesh;
      for (std::size_t f = 0; f < m.num_triangles(); ++f)
        subdivide({P * m.corner(f, 0), P * m.corner(f, 1), P * m.corner(f, 2)}, settings.max_edge,
                  tris);
      if (!tris.empty()) cluster(tris, 0, tris.size(), settings.max_radius, out);
      break;
    }
  }
  return out;
}

SphereModel generate_sphere_model(const robot::RobotModel& model, const RobotBodies& links,
                                  const SphereCoverSettings& settings) {
  SphereModel sm;
  sm.link_spheres.resize(model.links.size());
  for (const Body& b : links.bodies) {
    if (b.attached >= 0) continue;
    for (const Shape& s : b.shapes) {
      auto c = cover_shape(s, settings);
      sm.link_spheres[b.link].insert(sm.link_spheres[b.link].end(), c.begin(), c.end());
    }
  }
  return sm;
}

}  // namespace pickplan::collision
