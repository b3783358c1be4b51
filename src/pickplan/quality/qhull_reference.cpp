// Reference ε and wrench-space volume through Qhull: builds the whole 6-D hull.
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

#include "pickplan/quality/epsilon.hpp"

// Qhull's C headers define many macros: keep them last and in this file only.
#include <libqhull_r/qhull_ra.h>

namespace pickplan::quality {
namespace {

struct HullResult {
  bool ok = false;          // false: flat or degenerate input (no 6-D hull)
  double min_distance = 0;  // min over facets of the origin's distance inside the facet plane
  double volume = 0;
};

HullResult hull6(const std::vector<double>& coords, bool want_volume) {
  HullResult out;
  const int n = static_cast<int>(coords.size() / 6);
  if (n < 7) return out;
  FILE* sink = std::fopen("/dev/null", "w");
  auto qh = std::make_unique<qhT>();
  qh_zero(qh.get(), sink);
  std::vector<double> pts = coords;  // Qhull may modify its input
  char options[] = "qhull";
  const int code = qh_new_qhull(qh.get(), 6, n, pts.data(), False, options, nullptr, sink);
  if (code == 0) {
    out.ok = true;
    double m = std::numeric_limits<double>::infinity();
    qhT* q = qh.get();
    facetT* facet;
    for (facet = q->facet_list; facet && facet->next; facet = facet->next) {
      m = std::min(m, -facet->offset);  // normal·x + offset = 0, normal outward
    }
    out.min_distance = m;
    if (want_volume) {
      qh_getarea(q, q->facet_list);
      out.volume = q->totvol;
    }
  }
  qh_freeqhull(qh.get(), !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh.get(), &curlong, &totlong);
  if (sink != nullptr) std::fclose(sink);
  return out;
}

QualityResult from_hull(const HullResult& h, double tol) {
  QualityResult r;
  r.force_closure = h.ok && h.min_distance > tol;
  r.epsilon = r.force_closure ? h.min_distance : 0.0;
  return r;
}

}  // namespace

QualityResult epsilon_of_points_qhull(std::span<const Wrench> points, double tolerance) {
  std::vector<double> coords;
  coords.reserve(points.size() * 6);
  double scale = 0;
  for (const auto& p : points) {
    scale = std::max(scale, p.norm());
    for (int i = 0; i < 6; ++i) coords.push_back(p[i]);
  }
  return from_hull(hull6(coords, false), tolerance * scale);
}

QualityResult evaluate_epsilon_qhull(std::span<const Contact> contacts, const QualitySettings& s) {
  std::vector<Wrench> gens;
  std::vector<std::uint32_t> offsets;
  build_wrench_generators(contacts, s.wrench, gens, offsets);
  if (s.norm == QualityNorm::kL1) return epsilon_of_points_qhull(gens, s.tolerance);
  // L∞: every sum of one element per contact of {0} ∪ its generators.
  double count = 1, scale = 0;
  for (std::size_t c = 0; c + 1 < offsets.size(); ++c) {
    count *= offsets[c + 1] - offsets[c] + 1;
    double m = 0;
    for (auto i = offsets[c]; i < offsets[c + 1]; ++i) m = std::max(m, gens[i].norm());
    scale += m;
  }
  if (count > (1 << 20)) {
    throw InputError("evaluate_epsilon_qhull: the L-infinity Minkowski sum has too many points");
  }
  std::vector<double> coords;
  const std::size_t k = offsets.size() - 1;
  std::vector<std::uint32_t> idx(k);
  for (std::size_t c = 0; c < k; ++c) idx[c] = offsets[c];
  // idx[c] == offsets[c + 1] stands for the zero force.
  for (;;) {
    Wrench w = Wrench::Zero();
    for (std::size_t c = 0; c < k; ++c) {
      if (idx[c] < offsets[c + 1]) w += gens[idx[c]];
    }
    for (int i = 0; i < 6; ++i) coords.push_back(w[i]);
    std::size_t c = 0;
    while (c < k && ++idx[c] > offsets[c + 1]) {
      idx[c] = offsets[c];
      ++c;
    }
    if (c == k) break;
  }
  return from_hull(hull6(coords, false), s.tolerance * scale);
}

double wrench_space_volume(std::span<const Contact> contacts, const WrenchSpaceSettings& s) {
  std::vector<Wrench> gens;
  std::vector<std::uint32_t> offsets;
  build_wrench_generators(contacts, s, gens, offsets);
  std::vector<double> coords;
  for (const auto& g : gens) {
    for (int i = 0; i < 6; ++i) coords.push_back(g[i]);
  }
  const auto h = hull6(coords, true);
  return h.ok ? h.volume : 0.0;
}

}  // namespace pickplan::quality
