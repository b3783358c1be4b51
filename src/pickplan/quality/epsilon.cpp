// Fast exact ε: expanding-polytope search over the grasp wrench space's support function.
#include "pickplan/quality/epsilon.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace pickplan::quality {
namespace {

using Vec6 = Wrench;
using Id = std::uint32_t;
constexpr Id kNone = std::numeric_limits<Id>::max();

struct Facet {
  std::array<Id, 6> v;
  std::array<Id, 6> nbr;  // neighbour across the ridge opposite v[k]
  Vec6 n;                 // outward unit normal
  double d;               // plane offset n·x = d (signed distance of the plane from the origin)
  Id mark;
  bool alive;
};

struct HeapEntry {
  double d;
  Id facet;
  bool operator<(const HeapEntry& o) const { return d > o.d; }  // min-heap via std::*_heap
};

struct RidgeSlot {
  std::uint64_t hi, lo;  // the ridge's four non-apex vertices, sorted, packed
  Id facet;
  int slot;
  Id stamp;
};

struct Horizon {
  Id inside;  // visible facet
  int slot;
  Id outside;  // its non-visible neighbour
};

}  // namespace

struct QualityWorkspace::Impl {
  std::vector<Wrench> gens;
  std::vector<std::uint32_t> offsets;
  std::vector<Vec6> pts;
  std::vector<Facet> facets;
  std::vector<HeapEntry> heap;
  std::vector<Id> visible, stack, created;
  std::vector<Horizon> horizon;
  std::vector<RidgeSlot> table;
  Id table_stamp = 0;
  Vec6 interior = Vec6::Zero();
  Id stamp = 0;
};

QualityWorkspace::QualityWorkspace() : impl_(new Impl) {}
QualityWorkspace::~QualityWorkspace() { delete impl_; }
QualityWorkspace::QualityWorkspace(QualityWorkspace&& o) noexcept : impl_(o.impl_) {
  o.impl_ = nullptr;
}
QualityWorkspace& QualityWorkspace::operator=(QualityWorkspace&& o) noexcept {
  std::swap(impl_, o.impl_);
  return *this;
}

namespace {

using Impl = QualityWorkspace::Impl;

// Outward plane through the facet's six vertices (oriented away from the interior point).
void fit_plane(Impl& w, Facet& f) {
  Eigen::Matrix<double, 6, 5> M;
  const Vec6& p0 = w.pts[f.v[0]];
  for (int i = 1; i < 6; ++i) M.col(i - 1) = w.pts[f.v[i]] - p0;
  Eigen::HouseholderQR<Eigen::Matrix<double, 6, 5>> qr(M);
  f.n = qr.householderQ() * Vec6::Unit(5);
  if (f.n.dot(w.interior - p0) > 0) f.n = -f.n;
  f.d = f.n.dot(p0);
}

// With `plane` null the plane is fitted to the vertices (QR); otherwise it is given.
Id add_facet(Impl& w, const std::array<Id, 6>& v, const Vec6* normal = nullptr, double d = 0) {
  Facet f;
  f.v = v;
  f.nbr.fill(kNone);
  f.mark = 0;
  f.alive = true;
  if (normal == nullptr) {
    fit_plane(w, f);
  } else {
    f.n = *normal;
    f.d = d;
  }
  const Id id = static_cast<Id>(w.facets.size());
  w.facets.push_back(f);
  w.heap.push_back({f.d, id});
  std::push_heap(w.heap.begin(), w.heap.end());
  return id;
}

// Links the new facets to each other across their ridges that contain the new point: each
// such ridge is found twice; an open-addressing table keyed by the ridge's other four
// vertices pairs them in O(1) each.
void link_new_facets(Impl& w, Id apex) {
  std::size_t cap = 64;
  while (cap < 4 * 5 * w.created.size()) cap *= 2;
  if (w.table.size() < cap) w.table.resize(cap);
  const Id stamp = ++w.table_stamp;
  const std::size_t mask = cap - 1;
  for (Id fid : w.created) {
    const Facet& f = w.facets[fid];
    for (int j = 0; j < 6; ++j) {
      if (f.v[j] == apex) continue;
      std::array<Id, 4> q;
      int n = 0;
      for (int i = 0; i < 6; ++i) {
        if (i != j && f.v[i] != apex) q[n++] = f.v[i];
      }
      auto cs = [&q](int a, int b) {  // sorting network for four ids
        if (q[b] < q[a]) std::swap(q[a], q[b]);
      };
      cs(0, 1);
      cs(2, 3);
      cs(0, 2);
      cs(1, 3);
      cs(1, 2);
      const std::uint64_t hi = (std::uint64_t{q[0]} << 32) | q[1];
      const std::uint64_t lo = (std::uint64_t{q[2]} << 32) | q[3];
      std::uint64_t mix = (hi * 0x9e3779b97f4a7c15ULL) ^ (lo * 0xc2b2ae3d27d4eb4fULL);
      mix ^= mix >> 32;  // the table index uses the low bits: fold the high ones in
      mix *= 0xd6e8feb86659fd93ULL;
      mix ^= mix >> 29;
      std::size_t h = static_cast<std::size_t>(mix);
      for (;; ++h) {
        RidgeSlot& slot = w.table[h & mask];
        if (slot.stamp != stamp) {  // empty: remember this half of the pair
          slot = {hi, lo, fid, j, stamp};
          break;
        }
        if (slot.hi == hi && slot.lo == lo) {  // the other half: link both and free the slot
          w.facets[slot.facet].nbr[slot.slot] = fid;
          w.facets[fid].nbr[j] = slot.facet;
          slot.hi = slot.lo = ~std::uint64_t{0};  // tombstone keeps later probes going
          break;
        }
      }
    }
  }
}

// Adds point `s` (beyond facet `start`) to the polytope.
void expand(Impl& w, Id start, const Vec6& s, double tol) {
  const Id apex = static_cast<Id>(w.pts.size());
  w.pts.push_back(s);
  const Id stamp = ++w.stamp;
  w.visible.clear();
  w.stack.clear();
  w.stack.push_back(start);
  w.facets[start].mark = stamp;
  while (!w.stack.empty()) {
    const Id f = w.stack.back();
    w.stack.pop_back();
    w.visible.push_back(f);
    for (Id g : w.facets[f].nbr) {
      if (g == kNone || w.facets[g].mark == stamp) continue;
      const Facet& G = w.facets[g];
      if (G.n.dot(s) - G.d > tol) {
        w.facets[g].mark = stamp;
        w.stack.push_back(g);
      }
    }
  }
  w.horizon.clear();
  for (Id f : w.visible) {
    for (int k = 0; k < 6; ++k) {
      const Id g = w.facets[f].nbr[k];
      if (g != kNone && w.facets[g].mark != stamp) w.horizon.push_back({f, k, g});
    }
  }
  w.created.clear();
  for (const auto& h : w.horizon) {
    std::array<Id, 6> v = w.facets[h.inside].v;
    v[h.slot] = apex;
    // The new facet contains the ridge shared by the visible facet F and its hidden
    // neighbour G, so its normal lies in span(n_F, n_G): n = (n_F·a) n_G − (n_G·a) n_F with
    // a = apex − (a ridge vertex), both coefficients ≥ 0 (outward). O(6) instead of a QR.
    const Facet& F = w.facets[h.inside];
    const Facet& G = w.facets[h.outside];
    const Vec6 a = s - w.pts[F.v[(h.slot + 1) % 6]];
    Vec6 n = F.n.dot(a) * G.n - G.n.dot(a) * F.n;
    const double len = n.norm();
    Id nf;
    if (len > 1e-9 * a.norm()) {
      n /= len;
      nf = add_facet(w, v, &n, n.dot(s));
    } else {
      nf = add_facet(w, v);  // F and G (nearly) coplanar: fit the plane directly
    }
    w.facets[nf].nbr[h.slot] = h.outside;
    for (auto& x : w.facets[h.outside].nbr) {
      if (x == h.inside) x = nf;
    }
    w.created.push_back(nf);
  }
  link_new_facets(w, apex);
  for (Id f : w.visible) w.facets[f].alive = false;
}

// Hot kernel (bench_quality): ε of every scored grasp; the expansion loop works on the
// Impl workspace's facets and heap in place.
template <class Support>
QualityResult run_epa(Impl& w, Support&& support, double scale, const QualitySettings& s,
                      bool fc_only) {
  QualityResult r;
  const double tol = s.tolerance * scale;
  w.pts.clear();
  w.facets.clear();
  w.heap.clear();
  // Initial simplex: 7 affinely independent support points, or the GWS is flat.
  std::array<Vec6, 6> basis;
  w.pts.push_back(support(Vec6::Unit(0)));
  ++r.iterations;
  for (int k = 0; k < 6; ++k) {
    Vec6 dir = Vec6::Zero();
    double best = -1;
    for (int j = 0; j < 6; ++j) {  // axis least covered by the current span
      Vec6 e = Vec6::Unit(j);
      for (int b = 0; b < k; ++b) e -= basis[b].dot(e) * basis[b];
      if (e.squaredNorm() > best) {
        best = e.squaredNorm();
        dir = e;
      }
    }
    dir.normalize();
    const Vec6 sp = support(dir), sm = support(-dir);
    r.iterations += 2;
    const double ap = (sp - w.pts[0]).dot(dir), am = -(sm - w.pts[0]).dot(dir);
    if (std::max(ap, am) <= tol) return r;  // flat: no interior, not force closure
    Vec6 e = (ap >= am ? sp : sm) - w.pts[0];
    w.pts.push_back(ap >= am ? sp : sm);
    for (int b = 0; b < k; ++b) e -= basis[b].dot(e) * basis[b];
    basis[k] = e.normalized();
  }
  {
    // Simplex walk: while the origin is outside the simplex, replace the vertex opposite the
    // facet it lies beyond by the GWS support point in that facet's normal direction. Inside
    // → force closure; a support plane with the origin on or beyond it → not force closure.
    // Undecided after the step bound → the general search below, which also starts from
    // the walk's simplex (around the origin, so fewer expansions far from it).
    for (int step = 0; step < 64; ++step) {
      Eigen::Matrix<double, 6, 6> E;
      for (int j = 1; j < 7; ++j) E.col(j - 1) = w.pts[j] - w.pts[0];
      const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(E);
      const Vec6 lam = lu.solve(-w.pts[0]);
      double lam0 = 1.0 - lam.sum();
      int worst = 0;
      double worst_val = lam0;
      for (int i = 0; i < 6; ++i) {
        if (lam[i] < worst_val) {
          worst_val = lam[i];
          worst = i + 1;
        }
      }
      if (!std::isfinite(worst_val)) break;
      if (worst_val > 1e-12) {  // origin strictly inside: force closure
        if (fc_only) {
          r.force_closure = true;
          return r;
        }
        break;  // ε: start the search from this simplex, which contains the origin
      }
      // Outward normal of the facet opposite `worst`: −∇λ_worst.
      const Eigen::Matrix<double, 6, 6> Einv = lu.inverse();
      Vec6 n = worst == 0 ? Vec6(Einv.colwise().sum().transpose())
                          : Vec6(-Einv.row(worst - 1).transpose());
      n.normalize();
      const Vec6 p = support(n);
      ++r.iterations;
      if (n.dot(p) <= tol) return r;  // the GWS lies (up to tol) behind a plane through 0
      if (worst_val > -1e-12) break;  // origin on the facet: let the general search decide
      w.pts[worst] = p;
    }
  }
  w.interior.setZero();
  for (const auto& p : w.pts) w.interior += p;
  w.interior /= 7.0;
  // Facet normals of the simplex from its barycentric gradients: with E = [pⱼ − p₀],
  // λ₁..₆(x) = E⁻¹(x − p₀) and λ₀ = 1 − Σλ; facet i (opposite vertex i) has outward normal
  // −∇λᵢ. One 6×6 inverse instead of seven QR fits.
  Eigen::Matrix<double, 6, 6> E;
  for (int j = 1; j < 7; ++j) E.col(j - 1) = w.pts[j] - w.pts[0];
  const Eigen::Matrix<double, 6, 6> Einv = E.inverse();
  for (Id i = 0; i < 7; ++i) {
    std::array<Id, 6> v;
    int n = 0;
    for (Id j = 0; j < 7; ++j) {
      if (j != i) v[n++] = j;
    }
    Vec6 g = i == 0 ? Vec6(-Einv.colwise().sum().transpose()) : Vec6(Einv.row(i - 1).transpose());
    g = -g.normalized();
    add_facet(w, v, &g, g.dot(w.pts[v[0]]));
  }
  for (Id i = 0; i < 7; ++i) {
    for (int k = 0; k < 6; ++k) w.facets[i].nbr[k] = w.facets[i].v[k];  // facet j omits j
  }

  while (r.iterations < s.max_iterations) {
    while (!w.heap.empty() && !w.facets[w.heap.front().facet].alive) {
      std::pop_heap(w.heap.begin(), w.heap.end());
      w.heap.pop_back();
    }
    if (w.heap.empty()) break;
    const Id f = w.heap.front().facet;
    const Facet& F = w.facets[f];
    if (fc_only && F.d > tol) {  // origin strictly inside Q ⊂ GWS
      r.force_closure = true;
      r.epsilon = F.d;  // a lower bound only
      return r;
    }
    const Vec6 n = F.n;
    const double d = F.d;
    const Vec6 p = support(n);
    ++r.iterations;
    if (n.dot(p) <= d + tol) {
      // F's plane supports the GWS, so F is the GWS facet nearest the origin. Its plane was
      // derived from its neighbours' normals: refit it to its vertices and check again.
      Facet& Fm = w.facets[f];
      fit_plane(w, Fm);
      const Vec6 p2 = support(Fm.n);
      ++r.iterations;
      if (Fm.n.dot(p2) <= Fm.d + tol) {
        r.force_closure = Fm.d > tol;
        r.epsilon = r.force_closure ? Fm.d : 0.0;
        for (const auto& x : w.facets) r.facets += x.alive ? 1 : 0;
        return r;
      }
      std::pop_heap(w.heap.begin(), w.heap.end());  // re-queue with the refitted offset
      w.heap.back() = {Fm.d, f};
      std::push_heap(w.heap.begin(), w.heap.end());
      if (Fm.d > w.heap.front().d) continue;  // another facet is nearer now
      expand(w, f, p2, tol);
      continue;
    }
    expand(w, f, p, tol);
  }
  r.status = Status::kNoResult;
  return r;
}

double max_norm(const std::vector<Wrench>& g, std::size_t b, std::size_t e) {
  double m = 0;
  for (std::size_t i = b; i < e; ++i) m = std::max(m, g[i].norm());
  return m;
}

QualityResult evaluate(std::span<const Contact> contacts, const QualitySettings& s,
                       QualityWorkspace& ws, bool fc_only) {
  Impl& w = ws.impl();
  build_wrench_generators(contacts, s.wrench, w.gens, w.offsets);
  QualityResult r;
  if (w.gens.size() < 7) return r;  // fewer than 7 generators never span 6-D around 0
  if (s.norm == QualityNorm::kL1) {
    const double scale = max_norm(w.gens, 0, w.gens.size());
    auto support = [&w](const Vec6& u) -> Vec6 {
      std::size_t best = 0;
      double bd = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < w.gens.size(); ++i) {
        const double x = w.gens[i].dot(u);
        if (x > bd) {
          bd = x;
          best = i;
        }
      }
      return w.gens[best];
    };
    return run_epa(w, support, scale, s, fc_only);
  }
  double scale = 0;
  for (std::size_t c = 0; c + 1 < w.offsets.size(); ++c) {
    scale += max_norm(w.gens, w.offsets[c], w.offsets[c + 1]);
  }
  auto support = [&w](const Vec6& u) -> Vec6 {
    Vec6 sum = Vec6::Zero();
    for (std::size_t c = 0; c + 1 < w.offsets.size(); ++c) {
      // Each contact's set is conv({0} ∪ its generators): a finger may push less than 1.
      std::size_t best = w.offsets[c];
      double bd = 0;
      bool any = false;
      for (std::size_t i = w.offsets[c]; i < w.offsets[c + 1]; ++i) {
        const double x = w.gens[i].dot(u);
        if (x > bd) {
          bd = x;
          best = i;
          any = true;
        }
      }
      if (any) sum += w.gens[best];
    }
    return sum;
  };
  return run_epa(w, support, scale, s, fc_only);
}

}  // namespace

QualityResult evaluate_epsilon(std::span<const Contact> contacts, const QualitySettings& s,
                               QualityWorkspace& ws) {
  return evaluate(contacts, s, ws, false);
}

bool is_force_closure(std::span<const Contact> contacts, const QualitySettings& s,
                      QualityWorkspace& ws) {
  return evaluate(contacts, s, ws, true).force_closure;
}

QualityResult epsilon_of_points(std::span<const Wrench> points, double tolerance,
                                QualityWorkspace& ws) {
  Impl& w = ws.impl();
  QualityResult r;
  if (points.size() < 7) return r;
  double scale = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) throw InputError("epsilon_of_points: non-finite point");
    scale = std::max(scale, p.norm());
  }
  if (scale == 0) return r;
  QualitySettings s;
  s.tolerance = tolerance;
  auto support = [points](const Vec6& u) -> Vec6 {
    std::size_t best = 0;
    double bd = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double x = points[i].dot(u);
      if (x > bd) {
        bd = x;
        best = i;
      }
    }
    return points[best];
  };
  return run_epa(w, support, scale, s, false);
}

}  // namespace pickplan::quality
