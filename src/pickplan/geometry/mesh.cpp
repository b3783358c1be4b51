#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_hash.hpp"

#include <cmath>
#include <string>

#include "pickplan/core/error.hpp"

namespace pickplan::geometry {

TriangleMesh::TriangleMesh(std::vector<Vec3> vertices, std::vector<Tri> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {
  const auto n = vertices_.size();
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (triangles_[f][k] >= n) {
        throw InputError("triangle " + std::to_string(f) + " refers to vertex " +
                         std::to_string(triangles_[f][k]) + " but the mesh has only " +
                         std::to_string(n) + " vertices");
      }
    }
  }
  for (const auto& v : vertices_) {
    if (v.allFinite()) {
      bounds_.extend(v);
    } else {
      all_finite_ = false;
    }
  }
  face_normals_.resize(triangles_.size());
  face_areas_.resize(triangles_.size());
  double total = 0;
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const Vec3 c = (corner(f, 1) - corner(f, 0)).cross(corner(f, 2) - corner(f, 0));
    const double len = c.norm();
    if (std::isfinite(len) && len > 0) {
      face_normals_[f] = c / len;
      face_areas_[f] = 0.5 * len;
      total += 0.5 * len;
    } else {
      face_normals_[f].setZero();
      face_areas_[f] = 0;
    }
  }
  total_area_ = total;
}

std::vector<Vec3> TriangleMesh::vertex_normals() const {
  std::vector<Vec3> n(vertices_.size(), Vec3::Zero());
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const Vec3 w = face_normals_[f] * face_areas_[f];
    for (int k = 0; k < 3; ++k) n[triangles_[f][k]] += w;
  }
  for (auto& v : n) {
    const double len = v.norm();
    if (len > 0) v /= len;
  }
  return n;
}

TriangleMesh TriangleMesh::scaled(double s) const {
  std::vector<Vec3> v = vertices_;
  for (auto& p : v) p *= s;
  return TriangleMesh(std::move(v), triangles_);
}

TriangleMesh TriangleMesh::transformed(const Eigen::Matrix3d& R, const Vec3& t) const {
  std::vector<Vec3> v = vertices_;
  for (auto& p : v) p = R * p + t;
  return TriangleMesh(std::move(v), triangles_);
}

void hash_mesh(cache::Hasher& h, const TriangleMesh& mesh) {
  h.pod(mesh.num_vertices());
  h.bytes(mesh.vertices().data(), mesh.num_vertices() * sizeof(Vec3));
  h.pod(mesh.num_triangles());
  h.bytes(mesh.triangles().data(), mesh.num_triangles() * sizeof(Tri));
}

}  // namespace pickplan::geometry
