#pragma once
// Internal: edge incidence and union-find shared by validation, repair and the BVH (its planar
// components).
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry::detail {

inline bool index_degenerate(const Tri& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

/// One directed use of an undirected edge {lo, hi} by face `face`; forward = (lo -> hi).
struct HalfEdge {
  std::uint64_t key;  // (lo << 32) | hi
  std::uint32_t face;
  std::uint8_t forward;
  std::uint8_t slot;  // edge k of the face goes from corner k to corner (k+1)%3
};

/// Half-edges of all non-index-degenerate faces (mask[f] == 0 excludes f), sorted by key.
inline std::vector<HalfEdge> sorted_half_edges(const std::vector<Tri>& tris,
                                               const std::vector<char>* skip = nullptr) {
  std::vector<HalfEdge> e;
  e.reserve(tris.size() * 3);
  for (std::uint32_t f = 0; f < tris.size(); ++f) {
    const Tri& t = tris[f];
    if (index_degenerate(t) || (skip != nullptr && (*skip)[f])) continue;
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
      e.push_back({(std::uint64_t{lo} << 32) | hi, f, static_cast<std::uint8_t>(a == lo), k});
    }
  }
  std::sort(e.begin(), e.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  return e;
}

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

/// Signed volume contribution of triangle (a, b, c) relative to the reference point r.
inline double signed_tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& r) {
  return (a - r).dot((b - r).cross(c - r)) / 6.0;
}

}  // namespace pickplan::geometry::detail
