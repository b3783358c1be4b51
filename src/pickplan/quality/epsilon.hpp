#pragma once
// Grasp quality: force closure and the Ferrari–Canny ε (L1 and L∞), exactly.
//
// ε is the radius of the largest origin-centred ball inside the grasp wrench space (GWS):
//   L1: GWS = conv(all contact generators)          (unit sum of normal forces)
//   L∞: GWS = ⊕ᵢ conv({0} ∪ generators of contact i)  (each normal force ≤ 1)
// The fast method is an expanding-polytope search (EPA) driven only by the GWS's support
// function: it grows an inner polytope Q ⊂ GWS from support points, always refining the
// facet of Q nearest the origin, and stops when that facet's plane also supports the GWS —
// then it is a facet of the GWS and its distance is ε (exact up to `tolerance`). It never
// builds the whole 6-D hull, so it is much faster than Qhull (bench/bench_quality).
// A grasp is force closure iff ε > tolerance; otherwise ε is reported as 0.
#include <cstdint>
#include <span>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/quality/contact.hpp"

namespace pickplan::quality {

enum class QualityNorm : std::uint8_t { kL1, kLinf };

struct QualitySettings {
  WrenchSpaceSettings wrench;
  QualityNorm norm = QualityNorm::kL1;
  /// Relative tolerance (× the largest generator norm): ε is exact to it, and a grasp whose ε
  /// is below it is not force closure.
  double tolerance = 1e-12;
  int max_iterations = 20000;  ///< bound on polytope expansions
};

struct QualityResult {
  Status status = Status::kOk;  ///< kNoResult only if max_iterations ran out (never seen)
  bool force_closure = false;
  double epsilon = 0;  ///< Ferrari–Canny ε (0 when not force closure)
  int iterations = 0;  ///< support queries made
  int facets = 0;      ///< facets of the final inner polytope
};

/// Scratch memory of the fast method; keep one per thread and reuse it: after the first few
/// calls no call allocates.
class QualityWorkspace {
 public:
  QualityWorkspace();
  ~QualityWorkspace();
  QualityWorkspace(QualityWorkspace&&) noexcept;
  QualityWorkspace& operator=(QualityWorkspace&&) noexcept;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  Impl* impl_;
};

/// ε and force closure of a contact set (fast, exact).
QualityResult evaluate_epsilon(std::span<const Contact> contacts, const QualitySettings& s,
                               QualityWorkspace& ws);
/// Force closure only: stops as soon as the origin is provably inside (or outside) the GWS.
bool is_force_closure(std::span<const Contact> contacts, const QualitySettings& s,
                      QualityWorkspace& ws);

/// ε of an arbitrary generator set under the L1 norm (GWS = conv(points)); for testing and
/// for callers that build their own wrenches.
QualityResult epsilon_of_points(std::span<const Wrench> points, double tolerance,
                                QualityWorkspace& ws);

/// Reference implementation through Qhull (full 6-D hull; L∞ enumerates the Minkowski sum,
/// so it is limited to ≤ 2²⁰ sum points). Same result contract as evaluate_epsilon.
QualityResult evaluate_epsilon_qhull(std::span<const Contact> contacts, const QualitySettings& s);
QualityResult epsilon_of_points_qhull(std::span<const Wrench> points, double tolerance);

/// Volume of the L1 grasp wrench space (Qhull); 0 when it is flat.
double wrench_space_volume(std::span<const Contact> contacts, const WrenchSpaceSettings& s);

}  // namespace pickplan::quality
