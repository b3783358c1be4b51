#pragma once
// The medial planners' sites (medial_sites.cpp): what a site is, a hash grid over ball centres,
// principal axes of point sets, and the site finders over the medial axis as a graph (spikes and
// branches) and over surfaces of revolution.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/grid_cell.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/grasp/medial.hpp"

namespace pickplan::grasp::detail {

// Uniform hash grid over points (ball centres).
class PointGrid {
 public:
  PointGrid(const std::vector<Vec3>& pts, double cell) : pts_(pts), cell_(cell) {
    for (std::size_t i = 0; i < pts.size(); ++i)
      map_[geometry::grid_cell(pts[i], 1.0 / cell_)].push_back(i);
  }
  // Indices of points within `radius` of x.
  void within(const Vec3& x, double radius, std::vector<std::size_t>& out) const {
    out.clear();
    const int k = static_cast<int>(std::ceil(radius / cell_));
    const auto c = geometry::grid_cell(x, 1.0 / cell_);
    for (int dx = -k; dx <= k; ++dx)
      for (int dy = -k; dy <= k; ++dy)
        for (int dz = -k; dz <= k; ++dz) {
          const auto it = map_.find(c.offset(dx, dy, dz));
          if (it == map_.end()) continue;
          for (std::size_t i : it->second)
            if ((pts_[i] - x).squaredNorm() <= radius * radius) out.push_back(i);
        }
    std::sort(out.begin(), out.end());  // deterministic order
  }

 private:
  const std::vector<Vec3>& pts_;
  double cell_;
  std::unordered_map<geometry::GridCell, std::vector<std::size_t>,
                     geometry::GridCellHash>
      map_;
};

// One grasp site a medial planner found: where, which kind, the directions that define the
// approach family.
struct Site {
  MedialClass kind = MedialClass::kAxis;
  Vec3 center = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();     // kAxis: symmetry axis; planes: the sheet normal
  Vec3 inward = Vec3::UnitX();   // kPlaneRim: in-sheet direction from the rim inward
  Vec3 closing = Vec3::UnitY();  // kPoint, kAxis: along the ball's spokes (across the part)
  Vec3 bend = Vec3::UnitX();     // kAxis: second principal direction of the centres (⟂ axis)
  double radius = 0;
  bool revolution = false;     // kAxis from a circular slice (revolution_sites): no slide
  bool tip = false;            // kAxis at a spike's tip (tree_sites): approach along -axis
  bool branch = false;         // kPoint at a branching vertex (tree_sites): approach ±axis
  int passed = 0, failed = 0;  // proposals that passed the pre-checks; dry visits in a row
  bool dead = false;           // dropped: no proposal ever passed
};


// Eigen-decomposition of the covariance of points, eigenvalues descending.
struct Pca {
  Eigen::Vector3d values = Eigen::Vector3d::Zero();
  Eigen::Matrix3d vectors = Eigen::Matrix3d::Identity();  // columns, matching values
  Vec3 mean = Vec3::Zero();
};
template <class Get>
Pca pca(std::size_t n, Get&& get) {
  Pca r;
  if (n == 0) return r;
  for (std::size_t i = 0; i < n; ++i) r.mean += get(i);
  r.mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = get(i) - r.mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  for (int k = 0; k < 3; ++k) {
    r.values[k] = std::max(0.0, es.eigenvalues()[2 - k]);
    r.vectors.col(k) = es.eigenvectors().col(2 - k);
  }
  return r;
}

// Unit direction between a ball's two touching points (the closing direction across it).
Vec3 spoke_axis(const MedialBall& b);

// The part of v perpendicular to axis, unit (any perpendicular when v is parallel to it).
Vec3 perpendicular_part(const Vec3& v, const Vec3& axis);

// Sheet normal from the spokes of the balls (sign-aligned mean of their unit spokes).
Vec3 spoke_normal(const std::vector<MedialBall>& balls, const std::vector<std::size_t>& idx,
                  const Vec3& fallback);

// The medial axis as a graph (Przybylski et al.'s minimum spanning tree over the balls): the
// Euclidean MST of the kept centres over neighbours within `link` (Kruskal; a forest when the
// axis has gaps). Spikes: chains from a leaf (degree 1) to the first vertex of another degree,
// at least `min_chain` balls and longer than twice the tip ball's radius; each tip becomes an
// axis site approached along the spike from beyond its tip (a pen or a handle taken from its
// end), the spike direction from the chain's 4th ball to the tip. Branching vertices (degree
// ≥ 3, junctions such as a T or a star's centre) become point sites approached along the normal
// of the plane their branches span (the direction a star is taken from), closing across the
// vertex ball's spokes. Counts go to `spikes` / `branches`.
std::vector<Site> tree_sites(const std::vector<MedialBall>& balls,
                             const std::vector<std::size_t>& kept, double link, int min_chain,
                             long& spikes, long& branches);

// Circles about symmetry axes (Przybylski et al.'s "circles from several directions"): a
// part of revolution — a cap, a flange, a bottle's shoulder — is often wider than any
// inscribed ball of its own and yet fits the hand across its circular slice. Candidate axis
// lines: the axis sites' own lines (merged within 15° and 2 sample spacings) and the three
// principal axes of the mesh vertices through their mean. Along each line, every two sample
// spacings (at least 48 points over the part's span) a point is tried: kRays rays perpendicular to
// the line must all leave the part (exits, so the point is inside) at distances within 8 % + half a
// spacing of their mean (the slice is a circle about the line) no wider than `max_diameter`, with
// the surface normals there within the friction cone of radial (`cone_cos`). Each such slice
// becomes an axis site with the slice's radius (closing across the line; approach perpendicular to
// it or, on revisits, along it; never slid along the line) unless an axis site lies within one
// spacing of it, in six copies (the closing turned by 30° each). Returns the new sites; at
// most about `max_sites`.
std::vector<Site> revolution_sites(const ObjectContext& obj, const std::vector<Site>& sites,
                                   double spacing, double max_diameter, double cone_cos,
                                   std::size_t max_sites, const Deadline& deadline);

}  // namespace pickplan::grasp::detail
