#include "pickplan/geometry/mesh_bvh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <tuple>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/kernels.hpp"
#include "pickplan/geometry/detail/topology.hpp"

namespace pickplan::geometry {
namespace {

constexpr int kLeafSize = 4;
constexpr int kBins = 16;
// Below this depth splits follow the SAH; deeper ones split at the object median, which
// bounds the depth by kSahDepth + log2(n) < MeshBvh::kMaxDepth.
constexpr int kSahDepth = 56;

double half_area(const Aabb& b) {
  if (b.empty()) return 0;
  const Vec3 e = b.max - b.min;
  return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
}

// Closest point on segment [a, b] (b may equal a).
TrianglePoint closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, int ia, int ib) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  TrianglePoint r;
  r.barycentric.setZero();
  if (t <= 0) {
    r.point = a;
    r.feature = TriangleFeature::kVertex;
    r.index = static_cast<std::uint8_t>(ia);
    r.barycentric[ia] = 1;
  } else if (t >= 1) {
    r.point = b;
    r.feature = TriangleFeature::kVertex;
    r.index = static_cast<std::uint8_t>(ib);
    r.barycentric[ib] = 1;
  } else {
    r.point = a + t * ab;
    r.feature = TriangleFeature::kEdge;
    r.index = static_cast<std::uint8_t>(ia);  // edges run ia -> (ia + 1) % 3
    r.barycentric[ia] = 1 - t;
    r.barycentric[ib] = t;
  }
  return r;
}

TrianglePoint vertex_point(const Vec3& q, int k) {
  TrianglePoint r;
  r.point = q;
  r.barycentric.setZero();
  r.barycentric[k] = 1;
  r.feature = TriangleFeature::kVertex;
  r.index = static_cast<std::uint8_t>(k);
  return r;
}

TrianglePoint edge_point(const Vec3& q, int k, double wk, double wk1) {
  TrianglePoint r;
  r.point = q;
  r.barycentric.setZero();
  r.barycentric[k] = wk;
  r.barycentric[(k + 1) % 3] = wk1;
  r.feature = TriangleFeature::kEdge;
  r.index = static_cast<std::uint8_t>(k);
  return r;
}

inline double box_distance2(const double* lo, const double* hi, const Vec3& p) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
    d2 += d * d;
  }
  return d2;
}

void check_point(const Vec3& p, const char* where) {
  if (!p.allFinite()) {
    throw InputError(std::string("MeshBvh::") + where +
                     ": query point has a non-finite coordinate; pass a finite point");
  }
}

}  // namespace

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                        const Vec3& c) {
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  // Near-degenerate triangles: the region tests divide by ~0, so take the nearest edge point.
  const double cross2 = ab.cross(ac).squaredNorm();
  if (!(cross2 > 1e-24 * ab.squaredNorm() * ac.squaredNorm())) {
    TrianglePoint best = closest_on_segment(p, a, b, 0, 1);
    double best_d2 = (p - best.point).squaredNorm();
    const TrianglePoint s1 = closest_on_segment(p, b, c, 1, 2);
    const double d1 = (p - s1.point).squaredNorm();
    if (d1 < best_d2) {
      best = s1;
      best_d2 = d1;
    }
    const TrianglePoint s2 = closest_on_segment(p, c, a, 2, 0);
    if ((p - s2.point).squaredNorm() < best_d2) best = s2;
    return best;
  }

  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return vertex_point(a, 0);

  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return vertex_point(b, 1);

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return edge_point(a + t * ab, 0, 1 - t, t);
  }

  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return vertex_point(c, 2);

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);  // from a towards c; edge 2 runs c -> a
    return edge_point(a + t * ac, 2, t, 1 - t);
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return edge_point(b + t * (c - b), 1, 1 - t, t);
  }

  const double inv = 1.0 / (va + vb + vc);
  const double v = vb * inv;
  const double w = vc * inv;
  TrianglePoint r;
  r.point = a + v * ab + w * ac;
  r.barycentric = Vec3(1 - v - w, v, w);
  r.feature = TriangleFeature::kFace;
  r.index = 0;
  return r;
}

void MeshBvh::poll(std::size_t i, const char* step) const {
  if ((i & 0xfff) == 0 && stop_ != nullptr && stop_->expired()) {
    throw BudgetExceeded(std::string("the budget ran out building the mesh's BVH (") + step +
                         "); give a larger budget");
  }
}

MeshBvh::MeshBvh(const TriangleMesh& mesh, const Deadline& stop) {
  const Stopwatch watch;
  stop_ = &stop;
  const auto check = [&](const char* step) {
    if (stop.expired())
      throw BudgetExceeded(std::string("the budget ran out building the mesh's BVH (") + step +
                           "); give a larger budget");
  };
  std::vector<std::uint32_t> order;
  std::vector<Aabb> boxes;
  std::vector<Vec3> centroids;
  triangle_boxes(mesh, order, boxes, centroids);
  check("triangle boxes");
  if (order.empty()) {
    stop_ = nullptr;
    build_seconds_ = watch.seconds();
    return;
  }
  // Planar components of at least kMinPatchTriangles triangles are built into subtrees of
  // their own (see build), which become planar patches.
  const std::vector<Vec3> own = centroids;  // each triangle's own
  const std::vector<std::uint32_t> component = planar_components(mesh, order, boxes, centroids);
  check("planar components");
  nodes_.reserve(order.size());
  depth_ = build(order, boxes, centroids, own, component, 0,
                 static_cast<std::uint32_t>(order.size()), 0);
  check("tree");
  bounds_.min = Vec3(nodes_[0].lo[0], nodes_[0].lo[1], nodes_[0].lo[2]);
  bounds_.max = Vec3(nodes_[0].hi[0], nodes_[0].hi[1], nodes_[0].hi[2]);
  store_triangles(mesh, order);
  check("triangles");
  build_vertex_normals(mesh.vertices().size());
  check("vertex normals");
  build_edge_normals();
  check("normals");
  build_planar_patches();
  stop_ = nullptr;
  build_seconds_ = watch.seconds();
}

void MeshBvh::triangle_boxes(const TriangleMesh& mesh, std::vector<std::uint32_t>& order,
                             std::vector<Aabb>& boxes, std::vector<Vec3>& centroids) {
  boxes.resize(mesh.num_triangles());
  centroids.resize(mesh.num_triangles());
  order.reserve(mesh.num_triangles());
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    const Vec3& a = mesh.corner(f, 0);
    const Vec3& b = mesh.corner(f, 1);
    const Vec3& c = mesh.corner(f, 2);
    if (!a.allFinite() || !b.allFinite() || !c.allFinite()) continue;
    boxes[f].extend(a);
    boxes[f].extend(b);
    boxes[f].extend(c);
    centroids[f] = (a + b + c) / 3.0;
    order.push_back(static_cast<std::uint32_t>(f));
  }
}

std::vector<std::uint32_t> MeshBvh::planar_components(const TriangleMesh& mesh,
                                                      const std::vector<std::uint32_t>& order,
                                                      const std::vector<Aabb>& boxes,
                                                      std::vector<Vec3>& centroids) const {
  Aabb all;
  for (std::uint32_t f : order) all.extend(boxes[f]);
  const double scale = std::max(1e-300, (all.max - all.min).norm());
  std::vector<std::uint32_t> component(mesh.num_triangles(), kNoPatch);
  detail::UnionFind sets(mesh.num_triangles());
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> by_edge;
  by_edge.reserve(3 * order.size());
  for (std::uint32_t f : order) {
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = t[k], j = t[(k + 1) % 3];
      by_edge.emplace_back(std::min(i, j), std::max(i, j), f);
    }
  }
  poll(0, "planar components");
  std::sort(by_edge.begin(), by_edge.end());
  poll(0, "planar components");
  const double cos_max = std::cos(1e-6), max_offset = 1e-9 * scale;
  auto coplanar = [&](std::uint32_t f, std::uint32_t g) {
    const Vec3 nf = mesh.face_normal(f), ng = mesh.face_normal(g);
    if (nf.squaredNorm() == 0 || ng.squaredNorm() == 0 || nf.dot(ng) < cos_max) return false;
    for (int k = 0; k < 3; ++k)
      if (std::abs((mesh.corner(g, k) - mesh.corner(f, 0)).dot(nf)) > max_offset) return false;
    return true;
  };
  for (std::size_t e = 0; e + 1 < by_edge.size(); ++e) {
    poll(e + 1, "planar components");
    const auto& [a0, b0, f] = by_edge[e];
    const auto& [a1, b1, g] = by_edge[e + 1];
    if (a0 == a1 && b0 == b1 && f != g && coplanar(f, g)) sets.unite(f, g);
  }
  std::vector<std::uint32_t> size(mesh.num_triangles(), 0);
  for (std::uint32_t f : order) ++size[sets.find(f)];
  std::vector<Vec3> centre(mesh.num_triangles(), Vec3::Zero());
  for (std::uint32_t f : order) {
    const std::uint32_t r = sets.find(f);
    if (size[r] < kMinPatchTriangles) continue;
    component[f] = r;
    centre[r] += centroids[f] / size[r];
  }
  for (std::uint32_t f : order)
    if (component[f] != kNoPatch) centroids[f] = centre[component[f]];
  return component;
}

void MeshBvh::store_triangles(const TriangleMesh& mesh, const std::vector<std::uint32_t>& order) {
  const auto& verts = mesh.vertices();
  const std::size_t n = order.size();
  corners_.resize(n);
  tri_ids_ = order;
  face_normals_.resize(n);
  spheres_.resize(n);
  vertex_ids_.resize(n);
  for (std::size_t s = 0; s < n; ++s) {
    poll(s, "triangles");
    const std::uint32_t f = order[s];
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) corners_[s].p[k] = verts[t[k]];
    vertex_ids_[s] = t;
    face_normals_[s] = mesh.face_normal(f);
    const Vec3 &a = corners_[s].p[0], &b = corners_[s].p[1], &c = corners_[s].p[2];
    const Vec3 m = (a + b + c) / 3.0;
    spheres_[s] = {
        m,
        std::sqrt(std::max({(a - m).squaredNorm(), (b - m).squaredNorm(), (c - m).squaredNorm()}))};
  }
}

void MeshBvh::build_vertex_normals(std::size_t num_vertices) {
  vertex_normals_.assign(num_vertices, Vec3::Zero());
  for (std::size_t s = 0; s < corners_.size(); ++s) {
    poll(s, "vertex normals");
    const Vec3& nf = face_normals_[s];
    if (nf.squaredNorm() == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = corners_[s].p[(k + 1) % 3] - corners_[s].p[k];
      const Vec3 e2 = corners_[s].p[(k + 2) % 3] - corners_[s].p[k];
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      vertex_normals_[vertex_ids_[s][k]] += angle * nf;
    }
  }
  for (Vec3& v : vertex_normals_) {
    const double len = v.norm();
    if (len > 0) v /= len;
  }
}

void MeshBvh::build_edge_normals() {
  const std::size_t n = corners_.size();
  edge_normals_.resize(n);
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> edges;  // lo, hi, slot*3+k
  edges.reserve(3 * n);
  for (std::size_t s = 0; s < n; ++s) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = vertex_ids_[s][k];
      const std::uint32_t j = vertex_ids_[s][(k + 1) % 3];
      edges.emplace_back(std::min(i, j), std::max(i, j), static_cast<std::uint32_t>(3 * s + k));
    }
  }
  poll(0, "edges");
  std::sort(edges.begin(), edges.end());
  poll(0, "edge normals");
  for (std::size_t g = 0; g < edges.size();) {
    std::size_t h = g;
    Vec3 sum = Vec3::Zero();
    while (h < edges.size() && std::get<0>(edges[h]) == std::get<0>(edges[g]) &&
           std::get<1>(edges[h]) == std::get<1>(edges[g])) {
      sum += face_normals_[std::get<2>(edges[h]) / 3];
      ++h;
    }
    const double len = sum.norm();
    if (len > 0) sum /= len;
    for (std::size_t e = g; e < h; ++e) {
      const std::uint32_t code = std::get<2>(edges[e]);
      edge_normals_[code / 3][code % 3] = sum;
    }
    g = h;
  }
}

namespace {
// A subtree while the planar patches are built: whether its triangles are coplanar, and if so
// its plane, sums and the convex hull of its vertices.
struct PlanarSub {
  bool planar = false;
  Vec3 n = Vec3::Zero(), p0 = Vec3::Zero();  // representative normal and a point on the plane
  double angle = 0;   // bound of the angle between n and any triangle's normal
  double offset = 0;  // bound of any vertex's distance from the plane (p0, n)
  Vec3 normal_sum = Vec3::Zero(), area_normal = Vec3::Zero();
  std::uint32_t triangles = 0;
  std::vector<Vec3> pts;
  std::vector<std::uint32_t> ids;
  std::vector<std::uint32_t> mult;  // per point: how many of the triangles have it as a corner
};

// Strict convex hull of sub.pts (counter-clockwise about sub.n), in place.
void planar_hull(PlanarSub& sub) {
  const Vec3 t1 = sub.n.unitOrthogonal(), t2 = sub.n.cross(t1);
  struct Q {
    double x, y;
    std::uint32_t k;
  };
  std::vector<Q> q(sub.pts.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Vec3 d = sub.pts[i] - sub.p0;
    q[i] = {d.dot(t1), d.dot(t2), static_cast<std::uint32_t>(i)};
  }
  std::sort(q.begin(), q.end(), [](const Q& a, const Q& b) {
    return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.k < b.k;
  });
  // Copies of a vertex (the corners of neighbouring triangles) merge, their counts summed.
  {
    std::size_t w = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (w > 0 && q[i].x == q[w - 1].x && q[i].y == q[w - 1].y &&
          sub.ids[q[i].k] == sub.ids[q[w - 1].k]) {
        sub.mult[q[w - 1].k] += sub.mult[q[i].k];
        continue;
      }
      q[w++] = q[i];
    }
    q.resize(w);
  }
  std::vector<Q> h;
  h.reserve(q.size() + 1);
  auto cross = [](const Q& o, const Q& a, const Q& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  if (q.size() >= 3) {
    for (int pass = 0; pass < 2; ++pass) {
      const std::size_t start = h.size();
      for (std::size_t i = 0; i < q.size(); ++i) {
        const Q& c = pass == 0 ? q[i] : q[q.size() - 1 - i];
        while (h.size() >= start + 2 && cross(h[h.size() - 2], h.back(), c) <= 0) h.pop_back();
        h.push_back(c);
      }
      h.pop_back();
    }
  } else {
    h = q;
  }
  std::vector<Vec3> pts;
  std::vector<std::uint32_t> ids, mult;
  for (const Q& c : h) {
    pts.push_back(sub.pts[c.k]);
    ids.push_back(sub.ids[c.k]);
    mult.push_back(sub.mult[c.k]);
  }
  sub.pts = std::move(pts);
  sub.ids = std::move(ids);
  sub.mult = std::move(mult);
}
}  // namespace

void MeshBvh::build_planar_patches() {
  patch_of_node_.clear();
  patches_.clear();
  patch_hull_.clear();
  patch_hull_ids_.clear();
  patch_hull_corners_.clear();
  if (nodes_.empty()) return;
  const double scale = std::max(1e-300, (bounds_.max - bounds_.min).norm());
  const double max_offset = 1e-9 * scale, max_angle = 1e-6;
  patch_of_node_.assign(nodes_.size(), kNoPatch);
  auto angle_between = [](const Vec3& a, const Vec3& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
  };
  // Post-order over the tree (depth <= kMaxDepth): children first, then the node.
  auto visit = [&](auto&& self, std::uint32_t ni) -> PlanarSub {
    const Node& nd = nodes_[ni];
    PlanarSub r;
    if (nd.count > 0) {
      r.n = face_normals_[nd.first];
      r.p0 = corners_[nd.first].p[0];
      if (r.n.squaredNorm() == 0) return {};
      for (std::uint32_t s = nd.first; s < nd.first + nd.count; ++s) {
        const Vec3& fn = face_normals_[s];
        if (fn.squaredNorm() == 0) return {};
        r.angle = std::max(r.angle, angle_between(r.n, fn));
        const Corners& c = corners_[s];
        for (int k = 0; k < 3; ++k) {
          r.offset = std::max(r.offset, std::abs((c.p[k] - r.p0).dot(r.n)));
          r.pts.push_back(c.p[k]);
          r.ids.push_back(vertex_ids_[s][k]);
          r.mult.push_back(1);
        }
        const double area = 0.5 * (c.p[1] - c.p[0]).cross(c.p[2] - c.p[0]).norm();
        r.normal_sum += fn;
        r.area_normal += area * fn;
      }
      r.triangles = nd.count;
      if (r.angle > max_angle || r.offset > max_offset) return {};
    } else {
      PlanarSub a = self(self, ni + 1);
      PlanarSub b = self(self, nd.first);
      if (!a.planar || !b.planar) return {};
      const double turn = angle_between(a.n, b.n);
      double off = 0;
      for (const Vec3& p : b.pts) off = std::max(off, std::abs((p - a.p0).dot(a.n)));
      r.n = a.n;
      r.p0 = a.p0;
      r.angle = std::max(a.angle, turn + b.angle);
      r.offset = std::max(a.offset, off + b.offset);
      if (r.angle > max_angle || r.offset > max_offset) return {};
      r.normal_sum = a.normal_sum + b.normal_sum;
      r.area_normal = a.area_normal + b.area_normal;
      r.triangles = a.triangles + b.triangles;
      r.pts = std::move(a.pts);
      r.ids = std::move(a.ids);
      r.pts.insert(r.pts.end(), b.pts.begin(), b.pts.end());
      r.ids.insert(r.ids.end(), b.ids.begin(), b.ids.end());
      r.mult = std::move(a.mult);
      r.mult.insert(r.mult.end(), b.mult.begin(), b.mult.end());
    }
    r.planar = true;
    planar_hull(r);
    if (r.triangles >= kMinPatchTriangles && r.area_normal.norm() > 0) {
      patch_of_node_[ni] = static_cast<std::uint32_t>(patches_.size());
      patches_.push_back({r.area_normal.normalized(), r.normal_sum, r.area_normal, r.triangles,
                          static_cast<std::uint32_t>(patch_hull_.size()),
                          static_cast<std::uint32_t>(r.pts.size())});
      patch_hull_.insert(patch_hull_.end(), r.pts.begin(), r.pts.end());
      patch_hull_ids_.insert(patch_hull_ids_.end(), r.ids.begin(), r.ids.end());
      patch_hull_corners_.insert(patch_hull_corners_.end(), r.mult.begin(), r.mult.end());
    }
    return r;
  };
  visit(visit, 0);
  if (patches_.empty()) patch_of_node_.clear();
}

int MeshBvh::build(std::vector<std::uint32_t>& order, std::vector<Aabb>& boxes,
                   std::vector<Vec3>& centroids, const std::vector<Vec3>& own,
                   const std::vector<std::uint32_t>& component, std::uint32_t begin,
                   std::uint32_t end, int depth) {
  const auto node = static_cast<std::uint32_t>(nodes_.size());
  poll(node, "tree");
  nodes_.emplace_back();
  // A range that is one planar component alone splits by its triangles' own centroids.
  if (const std::uint32_t c = component[order[begin]]; c != kNoPatch) {
    bool alone = true;
    for (std::uint32_t i = begin; i < end && alone; ++i) alone = component[order[i]] == c;
    if (alone && centroids[order[begin]] != own[order[begin]]) {
      for (std::uint32_t i = begin; i < end; ++i) centroids[order[i]] = own[order[i]];
    }
  }
  Aabb bb;
  Aabb cb;
  for (std::uint32_t i = begin; i < end; ++i) {
    bb.extend(boxes[order[i]]);
    cb.extend(centroids[order[i]]);
  }
  for (int k = 0; k < 3; ++k) {
    nodes_[node].lo[k] = bb.min[k];
    nodes_[node].hi[k] = bb.max[k];
  }
  const std::uint32_t n = end - begin;
  if (n <= kLeafSize) {
    nodes_[node].first = begin;
    nodes_[node].count = n;
    return depth;
  }

  const Vec3 ext = cb.max - cb.min;
  std::uint32_t mid = begin + n / 2;
  int axis = 0;
  ext.maxCoeff(&axis);
  if (!(ext[axis] > 0)) {
    // All centroids coincide: any halving is as good as another.
  } else if (depth >= kSahDepth) {
    std::nth_element(
        order.begin() + begin, order.begin() + mid, order.begin() + end,
        [&](std::uint32_t x, std::uint32_t y) { return centroids[x][axis] < centroids[y][axis]; });
  } else {
    // Binned SAH over all three axes.
    double best_cost = std::numeric_limits<double>::infinity();
    int best_axis = -1;
    int best_split = 0;
    for (int ax = 0; ax < 3; ++ax) {
      if (!(ext[ax] > 0)) continue;
      std::array<Aabb, kBins> bin_box;
      std::array<std::uint32_t, kBins> bin_count{};
      const double scale = kBins / ext[ax];
      for (std::uint32_t i = begin; i < end; ++i) {
        const std::uint32_t f = order[i];
        const int b =
            std::min(kBins - 1, static_cast<int>((centroids[f][ax] - cb.min[ax]) * scale));
        bin_box[b].extend(boxes[f]);
        ++bin_count[b];
      }
      std::array<double, kBins> right_area{};
      std::array<std::uint32_t, kBins> right_count{};
      Aabb acc;
      std::uint32_t cnt = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.extend(bin_box[b]);
        cnt += bin_count[b];
        right_area[b] = half_area(acc);
        right_count[b] = cnt;
      }
      acc = Aabb{};
      cnt = 0;
      for (int b = 0; b + 1 < kBins; ++b) {  // split between bin b and b+1
        acc.extend(bin_box[b]);
        cnt += bin_count[b];
        if (cnt == 0 || right_count[b + 1] == 0) continue;
        const double cost = half_area(acc) * cnt + right_area[b + 1] * right_count[b + 1];
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = ax;
          best_split = b + 1;
        }
      }
    }
    if (best_axis >= 0) {
      const double scale = kBins / ext[best_axis];
      const double lo = cb.min[best_axis];
      auto it = std::partition(order.begin() + begin, order.begin() + end, [&](std::uint32_t f) {
        const int b = std::min(kBins - 1, static_cast<int>((centroids[f][best_axis] - lo) * scale));
        return b < best_split;
      });
      const auto m = static_cast<std::uint32_t>(it - order.begin());
      if (m > begin && m < end) mid = m;
    }
  }
  const int dl = build(order, boxes, centroids, own, component, begin, mid, depth + 1);
  const auto right = static_cast<std::uint32_t>(nodes_.size());
  nodes_[node].first = right;
  nodes_[node].count = 0;
  const int dr = build(order, boxes, centroids, own, component, mid, end, depth + 1);
  return std::max(dl, dr);
}

std::uint32_t MeshBvh::closest(const Vec3& p, double max_d2, ClosestPoint& out) const {
  out = ClosestPoint{};
  if (nodes_.empty()) return kNoSlot;
  struct Entry {
    std::uint32_t node;
    double d2;
  };
  Entry stack[kMaxDepth + 2];
  int sp = 0;
  double best = max_d2;
  std::uint32_t best_slot = kNoSlot;
  TrianglePoint best_tp;
  std::uint32_t node = 0;
  double node_d2 = box_distance2(nodes_[0].lo, nodes_[0].hi, p);
  for (;;) {
    if (node_d2 <= best) {
      const Node& nd = nodes_[node];
      if (nd.count > 0) {
        for (std::uint32_t s = nd.first; s < nd.first + nd.count; ++s) {
          const Corners& c = corners_[s];
          const TrianglePoint tp = closest_point_on_triangle(p, c.p[0], c.p[1], c.p[2]);
          const double d2 = (p - tp.point).squaredNorm();
          if (d2 < best || (best_slot == kNoSlot && d2 <= best)) {
            best = d2;
            best_slot = s;
            best_tp = tp;
          }
        }
      } else {
        const std::uint32_t l = node + 1;
        const std::uint32_t r = nd.first;
        const double dl = box_distance2(nodes_[l].lo, nodes_[l].hi, p);
        const double dr = box_distance2(nodes_[r].lo, nodes_[r].hi, p);
        const bool left_first = dl <= dr;
        const std::uint32_t near = left_first ? l : r;
        const std::uint32_t far = left_first ? r : l;
        const double dnear = left_first ? dl : dr;
        const double dfar = left_first ? dr : dl;
        if (dfar <= best) stack[sp++] = {far, dfar};
        node = near;
        node_d2 = dnear;
        continue;
      }
    }
    if (sp == 0) break;
    --sp;
    node = stack[sp].node;
    node_d2 = stack[sp].d2;
  }
  if (best_slot == kNoSlot) return kNoSlot;
  out.found = true;
  out.point = best_tp.point;
  out.distance = std::sqrt(best);
  out.triangle = tri_ids_[best_slot];
  out.feature = best_tp.feature;
  out.feature_index = best_tp.index;
  out.barycentric = best_tp.barycentric;
  return best_slot;
}

ClosestPoint MeshBvh::closest_point(const Vec3& p, double max_dist) const {
  check_point(p, "closest_point");
  if (!(max_dist >= 0)) {
    throw InputError("MeshBvh::closest_point: max_dist is " + std::to_string(max_dist) +
                     "; pass a non-negative distance (or infinity for no limit)");
  }
  ClosestPoint out;
  closest(p, max_dist * max_dist, out);
  return out;
}

Vec3 MeshBvh::pseudo_normal(std::uint32_t slot, const ClosestPoint& c) const {
  switch (c.feature) {
    case TriangleFeature::kFace:
      return face_normals_[slot];
    case TriangleFeature::kEdge:
      return edge_normals_[slot][c.feature_index];
    case TriangleFeature::kVertex:
      return vertex_normals_[vertex_ids_[slot][c.feature_index]];
  }
  return Vec3::Zero();
}

double MeshBvh::signed_distance(const Vec3& p) const {
  check_point(p, "signed_distance");
  ClosestPoint c;
  const std::uint32_t slot = closest(p, std::numeric_limits<double>::infinity(), c);
  if (slot == kNoSlot) return std::numeric_limits<double>::infinity();
  const double side = (p - c.point).dot(pseudo_normal(slot, c));
  return side < 0 ? -c.distance : c.distance;
}

bool MeshBvh::inside(const Vec3& p) const {
  check_point(p, "inside");
  // Outside the mesh's bounding box no point is inside (and an open mesh's pseudo-normal sign
  // is arbitrary far from it: its closest feature may be a boundary edge of an inward face).
  if (nodes_.empty() || (p.array() < bounds_.min.array()).any() ||
      (p.array() > bounds_.max.array()).any())
    return false;
  return signed_distance(p) < 0;
}

double MeshBvh::winding_number(const Vec3& p) const {
  check_point(p, "winding_number");
  double omega = 0;
  for (const Corners& c : corners_) {
    omega += detail::triangle_solid_angle(c.p[0] - p, c.p[1] - p, c.p[2] - p);
  }
  return omega / (4.0 * std::numbers::pi);
}

}  // namespace pickplan::geometry
