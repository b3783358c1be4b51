#include "pickplan/viewer/shapes.hpp"

#include <cmath>
#include <numbers>

#include "pickplan/geometry/primitives.hpp"

namespace pickplan::viewer {

namespace {

void push3(std::vector<float>& v, const Eigen::Vector3d& p) {
  v.push_back(static_cast<float>(p.x()));
  v.push_back(static_cast<float>(p.y()));
  v.push_back(static_cast<float>(p.z()));
}

}  // namespace

MeshArrays flat_arrays(const geometry::TriangleMesh& mesh, const collision::Pose& pose) {
  MeshArrays a;
  a.positions.reserve(9 * mesh.num_triangles());
  a.normals.reserve(9 * mesh.num_triangles());
  a.indices.reserve(3 * mesh.num_triangles());
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    const Eigen::Vector3d p0 = pose * mesh.corner(f, 0), p1 = pose * mesh.corner(f, 1),
                          p2 = pose * mesh.corner(f, 2);
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    if (!(n.norm() > 0) || !n.allFinite()) continue;  // degenerate: nothing to draw
    const Eigen::Vector3d u = n.normalized();
    for (const auto* p : {&p0, &p1, &p2}) {
      a.indices.push_back(static_cast<std::uint32_t>(a.num_vertices()));
      push3(a.positions, *p);
      push3(a.normals, u);
    }
  }
  return a;
}

void append(MeshArrays& a, const MeshArrays& b) {
  const auto base = static_cast<std::uint32_t>(a.num_vertices());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  for (auto i : b.indices) a.indices.push_back(base + i);
}

MeshArrays shape_arrays(const collision::Shape& s) {
  using K = collision::Shape::Kind;
  switch (s.kind) {
    case K::kBox:
      return flat_arrays(geometry::make_box(s.size), s.pose);
    case K::kCylinder:
      return flat_arrays(geometry::make_cylinder(s.radius, s.length, 32), s.pose);
    case K::kSphere:
      return flat_arrays(geometry::make_icosphere(s.radius, 2), s.pose);
    case K::kCapsule: {
      MeshArrays a = flat_arrays(geometry::make_cylinder(s.radius, s.length, 32), s.pose);
      for (double end : {-0.5, 0.5}) {
        collision::Pose cap = s.pose;
        cap.translate(Eigen::Vector3d(0, 0, end * s.length));
        append(a, flat_arrays(geometry::make_icosphere(s.radius, 2), cap));
      }
      return a;
    }
    case K::kMesh:
      return s.mesh ? flat_arrays(*s.mesh, s.pose) : MeshArrays{};
  }
  return {};
}

MeshArrays cone_arrays(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double height,
                       double radius, int segments) {
  const Eigen::Vector3d z = axis.normalized();
  const Eigen::Vector3d x = z.unitOrthogonal(), y = z.cross(x);
  std::vector<geometry::Vec3> v{Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, height)};
  std::vector<geometry::Tri> t;
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    v.emplace_back(radius * std::cos(a), radius * std::sin(a), height);
    const auto k = static_cast<std::uint32_t>(2 + i);
    const auto next = static_cast<std::uint32_t>(2 + (i + 1) % segments);
    t.push_back({0, next, k});  // side, seen from outside
    t.push_back({1, k, next});  // base cap
  }
  collision::Pose pose = collision::Pose::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = apex;
  return flat_arrays(geometry::TriangleMesh(std::move(v), std::move(t)), pose);
}

}  // namespace pickplan::viewer
