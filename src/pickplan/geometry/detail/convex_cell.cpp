#include "pickplan/geometry/detail/convex_cell.hpp"

#include <algorithm>

namespace pickplan::geometry::detail {

Aabb Cell::bounds() const {
  Aabb b;
  for (const auto& v : vertices) b.min = b.min.cwiseMin(v), b.max = b.max.cwiseMax(v);
  return b;
}

int Cell::plane_index(int id) const {
  for (std::size_t k = 0; k < planes.size(); ++k) {
    if (planes[k].id == id) return static_cast<int>(k);
  }
  return -1;
}

Cell box_cell(const Aabb& box) {
  Cell c;
  for (int axis = 0; axis < 3; ++axis) {
    CellPlane lo, hi;
    lo.n = -Vec3::Unit(axis), lo.d = -box.min[axis], lo.id = 2 * axis;
    hi.n = Vec3::Unit(axis), hi.d = box.max[axis], hi.id = 2 * axis + 1;
    c.planes.push_back(lo);
    c.planes.push_back(hi);
  }
  for (int k = 0; k < 8; ++k) {
    c.vertices.emplace_back((k & 1) ? box.max.x() : box.min.x(),
                            (k & 2) ? box.max.y() : box.min.y(),
                            (k & 4) ? box.max.z() : box.min.z());
    c.on.push_back({(k & 1) ? 1 : 0, (k & 2) ? 3 : 2, (k & 4) ? 5 : 4});
    c.inside.push_back(0);
  }
  return c;
}

Cell clip_cell(const Cell& cell, const CellPlane& plane, double eps) {
  const std::size_t n = cell.vertices.size();
  std::vector<double> s(n);
  bool below = false, above = false;
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = plane.n.dot(cell.vertices[i]) - plane.d;
    below = below || s[i] < -eps;
    above = above || s[i] > eps;
  }
  Cell out;
  if (!below || !above) return out;
  for (std::size_t i = 0; i < n; ++i) {
    if (s[i] > eps) continue;
    out.vertices.push_back(cell.vertices[i]);
    out.on.push_back(cell.on[i]);
    if (s[i] >= -eps) out.on.back().push_back(plane.id);
    out.inside.push_back(cell.inside[i]);
  }
  cell.for_each_edge([&](std::size_t i, std::size_t j, int a, int b) {
    if (!((s[i] < -eps && s[j] > eps) || (s[i] > eps && s[j] < -eps))) return;
    const double t = s[i] / (s[i] - s[j]);
    out.vertices.push_back(cell.vertices[i] + t * (cell.vertices[j] - cell.vertices[i]));
    out.on.push_back({a, b, plane.id});
    out.inside.push_back(-1);
  });
  out.planes = cell.planes;
  out.planes.push_back(plane);
  // Keep the facets: planes through at least three vertices.
  std::vector<CellPlane> facets;
  for (const auto& p : out.planes) {
    int count = 0;
    for (const auto& ids : out.on) count += std::count(ids.begin(), ids.end(), p.id) > 0;
    if (count >= 3) facets.push_back(p);
  }
  out.planes = std::move(facets);
  for (auto& ids : out.on) {
    std::erase_if(ids, [&](int id) { return out.plane_index(id) < 0; });
    std::sort(ids.begin(), ids.end());
  }
  return out;
}

ClippedSurface whole_surface(const TriangleMesh& mesh) {
  ClippedSurface s;
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      s.points.push_back(mesh.corner(f, k));
      s.tags.push_back({-1, -1});
    }
    s.start.push_back(static_cast<std::uint32_t>(s.points.size()));
    s.face.push_back(static_cast<std::uint32_t>(f));
  }
  return s;
}

void clip_surface(const ClippedSurface& in, const CellPlane& plane, ClippedSurface& out) {
  out.clear();
  for (std::size_t k = 0; k < in.size(); ++k) {
    const std::uint32_t b0 = in.start[k], m = in.start[k + 1] - b0;
    bool any_below = false, any_above = false;
    for (std::uint32_t i = 0; i < m; ++i) {
      const double s = plane.n.dot(in.points[b0 + i]) - plane.d;
      any_below = any_below || s < 0;
      any_above = any_above || s > 0;
    }
    if (!any_below) continue;  // on the other side, or lying in the plane
    const std::size_t first = out.points.size();
    if (!any_above) {
      out.points.insert(out.points.end(), in.points.begin() + b0, in.points.begin() + b0 + m);
      out.tags.insert(out.tags.end(), in.tags.begin() + b0, in.tags.begin() + b0 + m);
    } else {
      for (std::uint32_t i = 0; i < m; ++i) {
        const Vec3& a = in.points[b0 + i];
        const Vec3& b = in.points[b0 + (i + 1) % m];
        const PlaneTags& ta = in.tags[b0 + i];
        const PlaneTags& tb = in.tags[b0 + (i + 1) % m];
        const double da = plane.n.dot(a) - plane.d;
        const double db = plane.n.dot(b) - plane.d;
        if (da <= 0) {
          out.points.push_back(a);
          out.tags.push_back(da == 0 ? with_tag(ta, plane.id) : ta);
        }
        if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
          out.points.push_back(a + (da / (da - db)) * (b - a));
          out.tags.push_back(with_tag(common_tags(ta, tb), plane.id));
        }
      }
    }
    if (out.points.size() - first < 3) {
      out.points.resize(first), out.tags.resize(first);
      continue;
    }
    out.start.push_back(static_cast<std::uint32_t>(out.points.size()));
    out.face.push_back(in.face[k]);
  }
}

}  // namespace pickplan::geometry::detail
