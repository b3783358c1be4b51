#include "pickplan/collision/scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pickplan/core/error.hpp"

namespace pickplan::collision {

Shape Shape::box(const Vec3& size, const Pose& pose) {
  Shape s;
  s.kind = Kind::kBox;
  s.size = size;
  s.pose = pose;
  return s;
}
Shape Shape::cylinder(double radius, double length, const Pose& pose) {
  Shape s;
  s.kind = Kind::kCylinder;
  s.radius = radius;
  s.length = length;
  s.pose = pose;
  return s;
}
Shape Shape::capsule(double radius, double length, const Pose& pose) {
  Shape s = cylinder(radius, length, pose);
  s.kind = Kind::kCapsule;
  return s;
}
Shape Shape::sphere(double radius, const Pose& pose) {
  Shape s;
  s.kind = Kind::kSphere;
  s.radius = radius;
  s.pose = pose;
  return s;
}
Shape Shape::triangle_mesh(std::shared_ptr<const geometry::TriangleMesh> mesh, const Pose& pose) {
  Shape s;
  s.kind = Kind::kMesh;
  s.mesh = std::move(mesh);
  s.pose = pose;
  return s;
}

std::string_view to_string(Shape::Kind k) {
  switch (k) {
    case Shape::Kind::kBox:
      return "box";
    case Shape::Kind::kCylinder:
      return "cylinder";
    case Shape::Kind::kCapsule:
      return "capsule";
    case Shape::Kind::kSphere:
      return "sphere";
    case Shape::Kind::kMesh:
      return "mesh";
  }
  return "?";
}

namespace {
[[noreturn]] void fail(std::string_view where, const std::string& what) {
  throw InputError(std::string(where) + ": " + what);
}
void check_dim(std::string_view where, const char* name, double v) {
  if (!std::isfinite(v) || v < 0) {
    std::ostringstream os;
    os << name << " = " << v << " must be a finite non-negative length in metres";
    fail(where, os.str());
  }
}
}  // namespace

void validate(const Shape& s, std::string_view where) {
  if (!s.pose.matrix().allFinite()) fail(where, "pose has a NaN or infinite entry");
  const Eigen::Matrix3d R = s.pose.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0) {
    fail(where, "pose rotation is not a rotation (orthonormal, det +1); normalise the quaternion");
  }
  switch (s.kind) {
    case Shape::Kind::kBox:
      check_dim(where, "box size x", s.size.x());
      check_dim(where, "box size y", s.size.y());
      check_dim(where, "box size z", s.size.z());
      break;
    case Shape::Kind::kCylinder:
    case Shape::Kind::kCapsule:
      check_dim(where, "radius", s.radius);
      check_dim(where, "length", s.length);
      break;
    case Shape::Kind::kSphere:
      check_dim(where, "radius", s.radius);
      break;
    case Shape::Kind::kMesh:
      if (!s.mesh || s.mesh->empty()) fail(where, "mesh shape has no triangles");
      if (!s.mesh->all_finite()) fail(where, "mesh has a NaN or infinite vertex coordinate");
      break;
  }
}

int Scene::find_object(std::string_view name) const {
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (objects[i].name == name) return static_cast<int>(i);
  return -1;
}

std::size_t Scene::num_shapes() const {
  std::size_t n = 0;
  for (const auto& o : objects) n += o.shapes.size();
  for (const auto& a : attached) n += a.shapes.size();
  return n;
}

void AllowedCollisionMatrix::allow(int a, int b) {
  if (a > b) std::swap(a, b);
  pairs_.emplace(a, b);
}

bool AllowedCollisionMatrix::allowed(int a, int b) const {
  if (a > b) std::swap(a, b);
  return pairs_.count({a, b}) > 0;
}

AllowedCollisionMatrix AllowedCollisionMatrix::from_names(
    const robot::RobotModel& model, const std::vector<std::pair<std::string, std::string>>& names) {
  AllowedCollisionMatrix acm;
  for (const auto& [a, b] : names) {
    const int ia = model.find_link(a), ib = model.find_link(b);
    if (ia < 0 || ib < 0) {
      throw InputError("allowed collision pair (" + a + ", " + b + "): link '" + (ia < 0 ? a : b) +
                       "' is not in robot '" + model.name + "'; use the link names of the URDF");
    }
    acm.allow(ia, ib);
  }
  return acm;
}

std::vector<std::pair<int, int>> adjacent_link_pairs(const robot::RobotModel& model) {
  // Nearest ancestor with collision geometry (or the root if none), for every link.
  auto has_geom = [&](int l) { return !model.links[l].collision.empty(); };
  std::vector<std::pair<int, int>> out;
  for (std::size_t l = 0; l < model.links.size(); ++l) {
    if (!has_geom(static_cast<int>(l))) continue;
    int cur = static_cast<int>(l);
    for (const int j : robot::joints_to_root(model, static_cast<int>(l))) {
      cur = model.joints[j].parent_link;
      if (has_geom(cur)) break;
    }
    if (cur != static_cast<int>(l) && has_geom(cur))
      out.emplace_back(std::min<int>(cur, l), std::max<int>(cur, l));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace pickplan::collision
