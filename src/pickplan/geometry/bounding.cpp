#include "pickplan/geometry/bounding.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"

// Qhull is a C library with many macros; keep it last and out of every public header.
#include <libqhull_r/qhull_ra.h>

namespace pickplan::geometry {
namespace {

// ---------------------------------------------------------------------------------------------
// Qhull plumbing

/// A FILE* that collects Qhull's error and warning text in memory (falls back to /dev/null).
class ErrorSink {
 public:
  ErrorSink() {
    file_ = open_memstream(&buffer_, &size_);
    if (file_ == nullptr) file_ = std::fopen("/dev/null", "w");
  }
  ErrorSink(const ErrorSink&) = delete;
  ErrorSink& operator=(const ErrorSink&) = delete;
  ~ErrorSink() {
    if (file_ != nullptr) std::fclose(file_);
    std::free(buffer_);
  }
  FILE* file() const { return file_; }

  /// The first non-empty line written so far (Qhull's error summary), trimmed to `max_len`.
  std::string first_line(std::size_t max_len = 300) {
    if (file_ == nullptr) return {};
    std::fflush(file_);  // updates buffer_ and size_
    if (buffer_ == nullptr) return {};
    std::string text(buffer_, size_);
    std::size_t start = 0;
    while (start < text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      std::string line = text.substr(start, end - start);
      const auto first = line.find_first_not_of(" \t\r");
      if (first != std::string::npos) {
        line = line.substr(first);
        while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
        if (line.size() > max_len) line = line.substr(0, max_len) + "...";
        return line;
      }
      start = end + 1;
    }
    return {};
  }

 private:
  FILE* file_ = nullptr;
  char* buffer_ = nullptr;
  std::size_t size_ = 0;
};

/// Why a point set spans no volume ("" when it does, up to a relative tolerance). Exact and
/// nearly exact degeneracies get a specific message here; Qhull catches the subtler ones.
std::string degeneracy(std::span<const Vec3> pts) {
  Aabb box;
  for (const auto& p : pts) box.extend(p);
  const double tol = 1e-12 * std::max(box.diagonal(), std::numeric_limits<double>::min());
  const Vec3& a = pts[0];
  std::size_t ib = 0;
  double best = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double d = (pts[i] - a).norm();
    if (d > best) best = d, ib = i;
  }
  if (best <= tol) return "all points coincide";
  const Vec3 u = (pts[ib] - a) / best;
  std::size_t ic = 0;
  best = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const Vec3 d = pts[i] - a;
    const double off = (d - d.dot(u) * u).norm();
    if (off > best) best = off, ic = i;
  }
  if (best <= tol) return "the points are collinear";
  const Vec3 n = u.cross(pts[ic] - a).normalized();
  best = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) best = std::max(best, std::abs(n.dot(pts[i] - a)));
  if (best <= tol) return "the points are coplanar";
  return {};
}

/// Owns one reentrant Qhull instance; frees all of its memory on every exit path.
class QhullSession {
 public:
  explicit QhullSession(FILE* err) : qh_(std::make_unique<qhT>()) { qh_zero(qh_.get(), err); }
  QhullSession(const QhullSession&) = delete;
  QhullSession& operator=(const QhullSession&) = delete;
  ~QhullSession() {
    qh_freeqhull(qh_.get(), !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(qh_.get(), &curlong, &totlong);
  }
  qhT* get() const { return qh_.get(); }

 private:
  std::unique_ptr<qhT> qh_;
};

std::string fmt_point(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%g, %g, %g)", p.x(), p.y(), p.z());
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Surface covariance

/// Area-weighted first and second moments of a set of triangles (relative to `origin`).
struct SurfaceMoments {
  double area = 0;
  Vec3 first = Vec3::Zero();                         // integral of (x - origin) dA
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of (x - origin)(x - origin)^T dA

  void add_triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double A = 0.5 * (b - a).cross(c - a).norm();
    if (!(A > 0) || !std::isfinite(A)) return;
    const Vec3 s = a + b + c;
    area += A;
    first += A * s / 3.0;
    // For a triangle, E[x x^T] = (a a^T + b b^T + c c^T + s s^T) / 12 with s = a + b + c.
    second += (A / 12.0) *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }

  /// Covariance about the area centroid (requires area > 0).
  Eigen::Matrix3d covariance() const {
    const Vec3 mean = first / area;
    Eigen::Matrix3d cov = second / area - mean * mean.transpose();
    return 0.5 * (cov + cov.transpose());
  }
};

/// Principal axes (columns) of a symmetric 3x3 matrix, by decreasing eigenvalue.
Eigen::Matrix3d principal_axes(const Eigen::Matrix3d& cov) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d axes;
  // Eigen sorts eigenvalues increasingly; reverse so the widest spread comes first.
  for (int i = 0; i < 3; ++i) axes.col(i) = solver.eigenvectors().col(2 - i);
  return axes;
}

}  // namespace

Aabb compute_aabb(const TriangleMesh& mesh) { return mesh.bounds(); }

namespace {

// The points as Qhull's coordinates, after the checks a 3-d hull needs (at least 4 points,
// an index Qhull can hold, finite, not flat); InputError saying which fails.
std::vector<coordT> hull_input(std::span<const Vec3> points) {
  if (points.size() < 4) {
    throw InputError("convex_hull: got " + std::to_string(points.size()) +
                     " point(s) but a 3-d hull needs at least 4 points that are not coplanar");
  }
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 3)) {
    throw InputError("convex_hull: " + std::to_string(points.size()) +
                     " points are more than Qhull can index; decimate the input first");
  }
  std::vector<coordT> coords;
  coords.reserve(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i];
    if (!p.allFinite()) {
      throw InputError("convex_hull: point " + std::to_string(i) + " is not finite " +
                       fmt_point(p) + "; remove or repair non-finite points first");
    }
    coords.push_back(p.x());
    coords.push_back(p.y());
    coords.push_back(p.z());
  }

  if (const std::string why = degeneracy(points); !why.empty()) {
    throw InputError("convex_hull: " + why + " (" + std::to_string(points.size()) +
                     " points), so their hull has no volume; pass a solid (non-flat) point "
                     "set, or use a 2-d method for flat input");
  }
  return coords;
}

// The hull's triangles (input point ids, outward) as a mesh of the points they use.
TriangleMesh hull_mesh(std::span<const Vec3> points, const std::vector<std::array<int, 3>>& faces,
                       const std::vector<char>& used) {
  std::vector<std::uint32_t> remap(points.size(), 0);
  std::vector<Vec3> vertices;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!used[i]) continue;
    remap[i] = static_cast<std::uint32_t>(vertices.size());
    vertices.push_back(points[i]);
  }
  std::vector<Tri> triangles;
  triangles.reserve(faces.size());
  for (const auto& f : faces) {
    triangles.push_back({remap[static_cast<std::size_t>(f[0])],
                         remap[static_cast<std::size_t>(f[1])],
                         remap[static_cast<std::size_t>(f[2])]});
  }
  if (triangles.size() < 4) {
    throw InputError("convex_hull: Qhull returned only " + std::to_string(triangles.size()) +
                     " triangle(s); the input is degenerate (nearly flat); pass a solid point set");
  }
  return TriangleMesh(std::move(vertices), std::move(triangles));
}

}  // namespace

TriangleMesh convex_hull(std::span<const Vec3> points) {
  std::vector<coordT> coords = hull_input(points);
  ErrorSink sink;
  QhullSession session(sink.file());
  qhT* qh = session.get();
  char options[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False,
                                    options, nullptr, sink.file());
  if (exitcode != qh_ERRnone) {
    const std::string detail = sink.first_line();
    const std::string reason = detail.empty() ? "" : " (Qhull: " + detail + ")";
    if (exitcode == qh_ERRsingular || exitcode == qh_ERRprec) {
      throw InputError("convex_hull: the " + std::to_string(points.size()) +
                       " points are nearly coplanar or collinear, so their hull has no "
                       "volume at double precision" +
                       reason +
                       "; pass a solid (non-flat) point set, or use a 2-d method for flat input");
    }
    throw InputError("convex_hull: Qhull failed with exit code " + std::to_string(exitcode) +
                     " on " + std::to_string(points.size()) + " points" + reason +
                     "; check the input for extreme or nearly degenerate coordinates");
  }

  // Collect the triangles (as input point ids) and orient each one with its facet's outward
  // normal. With "Qt" every facet is a simplex (tricoplanar pieces share their parent's
  // normal, which is still outward).
  std::vector<std::array<int, 3>> faces;
  faces.reserve(static_cast<std::size_t>(qh->num_facets));
  std::vector<char> used(points.size(), 0);
  facetT* facet = nullptr;
  vertexT* vertex = nullptr;
  vertexT** vertexp = nullptr;
  FORALLfacets {
    std::array<int, 3> ids{};
    int k = 0;
    FOREACHvertex_(facet->vertices) {
      if (k < 3) ids[k] = qh_pointid(qh, vertex->point);
      ++k;
    }
    if (k != 3) continue;  // cannot happen with "Qt"; skip rather than emit a bad face
    bool valid = true;
    for (int id : ids) valid = valid && id >= 0 && static_cast<std::size_t>(id) < points.size();
    if (!valid) continue;
    const Vec3& a = points[ids[0]];
    const Vec3& b = points[ids[1]];
    const Vec3& c = points[ids[2]];
    const Vec3 outward(facet->normal[0], facet->normal[1], facet->normal[2]);
    double side = (b - a).cross(c - a).dot(outward);
    if (side == 0) {
      // Zero-area triangle: its winding has no geometric effect; take Qhull's orientation flag
      // so the choice is still deterministic.
      side = facet->toporient ? 1.0 : -1.0;
    }
    if (side < 0) std::swap(ids[1], ids[2]);
    faces.push_back(ids);
    for (int id : ids) used[static_cast<std::size_t>(id)] = 1;
  }

  return hull_mesh(points, faces, used);
}

TriangleMesh convex_hull(const TriangleMesh& mesh) {
  std::vector<Vec3> points;
  auto take = [&](std::size_t v) {
    const Vec3& p = mesh.vertex(v);
    if (!p.allFinite()) {
      throw InputError("convex_hull: mesh vertex " + std::to_string(v) + " is not finite " +
                       fmt_point(p) + "; repair the mesh (drop non-finite vertices) first");
    }
    points.push_back(p);
  };
  if (mesh.num_triangles() == 0) {
    points.reserve(mesh.num_vertices());
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) take(v);
  } else {
    std::vector<char> referenced(mesh.num_vertices(), 0);
    for (const auto& t : mesh.triangles()) {
      for (auto v : t) referenced[v] = 1;
    }
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
      if (referenced[v]) take(v);
    }
  }
  return convex_hull(std::span<const Vec3>(points));
}

Obb compute_pca_obb(const TriangleMesh& mesh) {
  std::vector<Vec3> finite;
  finite.reserve(mesh.num_vertices());
  for (const auto& p : mesh.vertices()) {
    if (p.allFinite()) finite.push_back(p);
  }
  if (finite.empty()) {
    throw InputError("compute_pca_obb: the mesh has no finite vertex (" +
                     std::to_string(mesh.num_vertices()) +
                     " vertices in total); load or repair the mesh first");
  }
  // Work relative to the bounds' centre so the moments do not lose precision far from the
  // origin.
  const Vec3 origin = mesh.bounds().center();

  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  bool have_cov = false;
  std::optional<TriangleMesh> hull;
  if (finite.size() >= 4) {
    try {
      hull = convex_hull(std::span<const Vec3>(finite));
    } catch (const InputError&) {
      hull.reset();  // flat or degenerate: use the mesh's own surface below
    }
  }
  auto surface_cov = [&](const TriangleMesh& m) {
    SurfaceMoments mom;
    for (std::size_t f = 0; f < m.num_triangles(); ++f) {
      const Vec3 a = m.corner(f, 0) - origin;
      const Vec3 b = m.corner(f, 1) - origin;
      const Vec3 c = m.corner(f, 2) - origin;
      if (!a.allFinite() || !b.allFinite() || !c.allFinite()) continue;
      mom.add_triangle(a, b, c);
    }
    if (mom.area > 0 && std::isfinite(mom.area)) {
      cov = mom.covariance();
      have_cov = cov.allFinite();
    }
  };
  if (hull) surface_cov(*hull);
  if (!have_cov) surface_cov(mesh);
  if (!have_cov) {
    // No surface area at all: covariance of the finite vertices as a point cloud.
    Vec3 mean = Vec3::Zero();
    for (const auto& p : finite) mean += p - origin;
    mean /= static_cast<double>(finite.size());
    cov.setZero();
    for (const auto& p : finite) {
      const Vec3 d = p - origin - mean;
      cov += d * d.transpose();
    }
    cov /= static_cast<double>(finite.size());
  }

  const Eigen::Matrix3d axes = principal_axes(cov);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const auto& p : finite) {
    const Vec3 q = axes.transpose() * (p - origin);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Vec3 half = 0.5 * (hi - lo);
  const Vec3 mid = 0.5 * (hi + lo);

  // Sort the axes by decreasing extent (stable, so ties keep the eigenvalue order).
  std::array<int, 3> order{0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return half[i] > half[j]; });
  Obb box;
  for (int k = 0; k < 3; ++k) {
    box.axes.col(k) = axes.col(order[k]).normalized();
    box.half_extents[k] = half[order[k]];
  }
  // Right-handed frame: flipping the last axis changes neither the box nor its extents.
  box.axes.col(2) = box.axes.col(0).cross(box.axes.col(1)).normalized();
  box.center = origin + axes * mid;
  return box;
}

}  // namespace pickplan::geometry
