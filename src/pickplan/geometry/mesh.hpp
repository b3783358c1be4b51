#pragma once
// TriangleMesh: the object model every later module starts from.
// Immutable after construction; normals and areas are computed once and cached.
// Units: metres (loaders convert; see mesh_io.hpp).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace pickplan::geometry {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<std::uint32_t, 3>;

/// Axis-aligned box. A default-constructed box is empty (min > max).
struct Aabb {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Aabb& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
  Vec3 extent() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
  Vec3 center() const { return empty() ? Vec3::Zero() : Vec3(0.5 * (min + max)); }
  double diagonal() const { return extent().norm(); }
};

class TriangleMesh {
 public:
  TriangleMesh() = default;
  /// Takes ownership of the arrays. Throws InputError when a triangle index is out of range.
  /// Non-finite coordinates are allowed here (validation reports them); such vertices are
  /// left out of bounds() and their triangles get zero normal and area.
  TriangleMesh(std::vector<Vec3> vertices, std::vector<Tri> triangles);

  std::size_t num_vertices() const { return vertices_.size(); }
  std::size_t num_triangles() const { return triangles_.size(); }
  bool empty() const { return triangles_.empty(); }

  const std::vector<Vec3>& vertices() const { return vertices_; }
  const std::vector<Tri>& triangles() const { return triangles_; }
  const Vec3& vertex(std::size_t i) const { return vertices_[i]; }
  const Tri& triangle(std::size_t f) const { return triangles_[f]; }
  /// Corner k (0..2) of triangle f.
  const Vec3& corner(std::size_t f, int k) const { return vertices_[triangles_[f][k]]; }

  /// Unit normals from the winding (counter-clockwise seen from outside); zero if degenerate.
  const std::vector<Vec3>& face_normals() const { return face_normals_; }
  const Vec3& face_normal(std::size_t f) const { return face_normals_[f]; }
  const std::vector<double>& face_areas() const { return face_areas_; }
  double face_area(std::size_t f) const { return face_areas_[f]; }
  double total_area() const { return total_area_; }
  Vec3 face_centroid(std::size_t f) const {
    return (corner(f, 0) + corner(f, 1) + corner(f, 2)) / 3.0;
  }
  /// Bounds of the finite vertices referenced or not.
  const Aabb& bounds() const { return bounds_; }
  /// True when every coordinate is finite.
  bool all_finite() const { return all_finite_; }

  /// Area-weighted vertex normals (computed on demand, not cached).
  std::vector<Vec3> vertex_normals() const;
  /// Copy with every vertex multiplied by `s`.
  TriangleMesh scaled(double s) const;
  /// Copy with vertices mapped through p -> R p + t (R a rotation matrix).
  TriangleMesh transformed(const Eigen::Matrix3d& R, const Vec3& t) const;

 private:
  std::vector<Vec3> vertices_;
  std::vector<Tri> triangles_;
  std::vector<Vec3> face_normals_;
  std::vector<double> face_areas_;
  double total_area_ = 0;
  Aabb bounds_;
  bool all_finite_ = true;
};

}  // namespace pickplan::geometry
