#include "pickplan/geometry/primitives.hpp"

#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "pickplan/core/error.hpp"

namespace pickplan::geometry {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

Tri tri(std::size_t a, std::size_t b, std::size_t c) {
  return {static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b),
          static_cast<std::uint32_t>(c)};
}

}  // namespace

TriangleMesh make_box(const Vec3& size, int n) {
  require(size.allFinite() && (size.array() > 0).all(), "make_box: sizes must be positive");
  require(n >= 1 && n <= 1000, "make_box: subdivisions must be in [1, 1000]");
  const Vec3 h = 0.5 * size;
  std::vector<Vec3> v;
  std::vector<Tri> t;
  std::map<std::array<int, 3>, std::uint32_t> index;  // integer lattice -> vertex
  auto vid = [&](int i, int j, int k) {
    auto [it, inserted] = index.try_emplace({i, j, k}, static_cast<std::uint32_t>(v.size()));
    if (inserted) {
      v.emplace_back(-h.x() + size.x() * i / n, -h.y() + size.y() * j / n,
                     -h.z() + size.z() * k / n);
    }
    return it->second;
  };
  // For each axis a and side s, the face spans the other two axes (u, w) with u×w = ±a.
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          auto at = [&](int di, int dj) {
            std::array<int, 3> c{};
            c[a] = side * n;
            c[u] = i + di;
            c[w] = j + dj;
            return vid(c[0], c[1], c[2]);
          };
          const auto p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          if (side == 1) {  // normal +a: (u, w) counter-clockwise
            t.push_back(tri(p00, p10, p11));
            t.push_back(tri(p00, p11, p01));
          } else {
            t.push_back(tri(p00, p11, p10));
            t.push_back(tri(p00, p01, p11));
          }
        }
      }
    }
  }
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_uv_sphere(double radius, int slices, int stacks) {
  require(std::isfinite(radius) && radius > 0, "make_uv_sphere: radius must be positive");
  require(slices >= 3 && stacks >= 2 && slices <= 100000 && stacks <= 100000,
          "make_uv_sphere: need slices >= 3 and stacks >= 2");
  std::vector<Vec3> v;
  std::vector<Tri> t;
  v.emplace_back(0, 0, radius);  // north pole 0
  for (int i = 1; i < stacks; ++i) {
    const double th = std::numbers::pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double ph = kTwoPi * j / slices;
      v.emplace_back(radius * std::sin(th) * std::cos(ph), radius * std::sin(th) * std::sin(ph),
                     radius * std::cos(th));
    }
  }
  const std::size_t south = v.size();
  v.emplace_back(0, 0, -radius);
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + ((j % slices + slices) % slices); };
  for (int j = 0; j < slices; ++j) t.push_back(tri(0, ring(1, j), ring(1, j + 1)));
  for (int i = 1; i + 1 < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      t.push_back(tri(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)));
      t.push_back(tri(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)));
    }
  }
  for (int j = 0; j < slices; ++j)
    t.push_back(tri(south, ring(stacks - 1, j + 1), ring(stacks - 1, j)));
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_icosphere(double radius, int subdivisions) {
  require(std::isfinite(radius) && radius > 0, "make_icosphere: radius must be positive");
  require(subdivisions >= 0 && subdivisions <= 8, "make_icosphere: subdivisions must be in [0, 8]");
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                         {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Tri> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = mid.try_emplace(key, static_cast<std::uint32_t>(v.size()));
      if (inserted) v.push_back((v[a] + v[b]).normalized());
      return it->second;
    };
    std::vector<Tri> next;
    next.reserve(t.size() * 4);
    for (const auto& f : t) {
      const auto ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    t = std::move(next);
  }
  for (auto& p : v) p *= radius;
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_cylinder(double radius, double height, int segments) {
  require(std::isfinite(radius) && radius > 0 && std::isfinite(height) && height > 0,
          "make_cylinder: radius and height must be positive");
  require(segments >= 3 && segments <= 1000000, "make_cylinder: need segments >= 3");
  std::vector<Vec3> v;
  std::vector<Tri> t;
  const double hz = 0.5 * height;
  for (int j = 0; j < segments; ++j) {
    const double ph = kTwoPi * j / segments;
    v.emplace_back(radius * std::cos(ph), radius * std::sin(ph), -hz);
    v.emplace_back(radius * std::cos(ph), radius * std::sin(ph), hz);
  }
  const std::size_t bottom = v.size();
  v.emplace_back(0, 0, -hz);
  const std::size_t top = v.size();
  v.emplace_back(0, 0, hz);
  for (int j = 0; j < segments; ++j) {
    const std::size_t b0 = 2 * j, t0 = 2 * j + 1;
    const std::size_t b1 = 2 * ((j + 1) % segments), t1 = b1 + 1;
    t.push_back(tri(b0, b1, t1));
    t.push_back(tri(b0, t1, t0));
    t.push_back(tri(bottom, b1, b0));
    t.push_back(tri(top, t0, t1));
  }
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_torus(double major, double minor, int major_segments, int minor_segments) {
  require(std::isfinite(major) && std::isfinite(minor) && minor > 0 && major > minor,
          "make_torus: need major > minor > 0");
  require(major_segments >= 3 && minor_segments >= 3 && major_segments <= 100000 &&
              minor_segments <= 100000,
          "make_torus: need at least 3 segments each way");
  std::vector<Vec3> v;
  std::vector<Tri> t;
  for (int i = 0; i < major_segments; ++i) {
    const double u = kTwoPi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double w = kTwoPi * j / minor_segments;
      const double rr = major + minor * std::cos(w);
      v.emplace_back(rr * std::cos(u), rr * std::sin(u), minor * std::sin(w));
    }
  }
  auto id = [&](int i, int j) {
    return static_cast<std::size_t>((i % major_segments) * minor_segments + (j % minor_segments));
  };
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) {
      t.push_back(tri(id(i, j), id(i + 1, j), id(i + 1, j + 1)));
      t.push_back(tri(id(i, j), id(i + 1, j + 1), id(i, j + 1)));
    }
  }
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_prism(const std::vector<Eigen::Vector2d>& outline, double height) {
  require(std::isfinite(height) && height > 0, "make_prism: height must be positive");
  const std::size_t n = outline.size();
  require(n >= 3 && n <= 10000, "make_prism: the outline needs 3 to 10000 points");
  for (const auto& p : outline) require(p.allFinite(), "make_prism: outline has NaN/Inf points");
  auto cross2 = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  double area2 = 0;
  for (std::size_t i = 0; i < n; ++i) area2 += cross2(outline[i], outline[(i + 1) % n]);
  require(area2 != 0, "make_prism: the outline encloses no area");
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = area2 > 0 ? i : n - 1 - i;  // make it CCW
  // Ear clipping on the CCW polygon.
  std::vector<std::array<std::size_t, 3>> cap;
  std::vector<std::size_t> poly = order;
  std::size_t guard = 0;
  while (poly.size() > 3) {
    require(++guard < 4 * n * n, "make_prism: the outline is not a simple polygon");
    bool clipped = false;
    for (std::size_t i = 0; i < poly.size() && !clipped; ++i) {
      const std::size_t ia = poly[(i + poly.size() - 1) % poly.size()], ib = poly[i],
                        ic = poly[(i + 1) % poly.size()];
      const auto &a = outline[ia], &b = outline[ib], &c = outline[ic];
      if (cross2(b - a, c - b) <= 0) continue;  // reflex or straight
      bool empty = true;
      for (auto j : poly) {
        if (j == ia || j == ib || j == ic) continue;
        const auto& p = outline[j];
        if (cross2(b - a, p - a) >= 0 && cross2(c - b, p - b) >= 0 && cross2(a - c, p - c) >= 0) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      cap.push_back({ia, ib, ic});
      poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
    }
    require(clipped, "make_prism: the outline is not a simple polygon (it crosses itself)");
  }
  cap.push_back({poly[0], poly[1], poly[2]});

  std::vector<Vec3> v;
  std::vector<Tri> t;
  const double hz = 0.5 * height;
  for (const auto& p : outline) v.emplace_back(p.x(), p.y(), -hz);  // bottom i
  for (const auto& p : outline) v.emplace_back(p.x(), p.y(), hz);   // top n + i
  for (const auto& c : cap) {
    t.push_back(tri(n + c[0], n + c[1], n + c[2]));  // top faces +z
    t.push_back(tri(c[0], c[2], c[1]));              // bottom faces -z
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k], j = order[(k + 1) % n];
    t.push_back(tri(i, j, n + j));
    t.push_back(tri(i, n + j, n + i));
  }
  return TriangleMesh(std::move(v), std::move(t));
}

TriangleMesh make_demo_bracket() {
  const double mm = 1e-3;
  return make_prism(
      {{0, 0}, {40 * mm, 0}, {40 * mm, 4 * mm}, {4 * mm, 4 * mm}, {4 * mm, 30 * mm}, {0, 30 * mm}},
      20 * mm);
}

}  // namespace pickplan::geometry
