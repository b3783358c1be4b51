#pragma once
// Certifying a straight joint-space motion a → b free (free bubbles / adaptive bisection,
// Schwarzer, Saha & Latombe 2005): per term (a body against the obstacles, a pair of bodies)
// a clearance g that is a lower bound of the true gap, and a bound B of how much that gap
// can shrink along the whole motion (it changes at most B·|t − s| between parameters s and t).
// A sub-motion [s, t] is free for the term when g(s) + g(t) > B·(t − s): were the gap ≤ 0 at
// some t* inside, g(s) ≤ B·(t* − s) and g(t) ≤ B·(t − t*). Sub-motions that fail are halved,
// level by level, their midpoints' clearances computed up to eight at a time, and only for
// the terms that failed (a sub-motion of a proved one is proved), each capped at what the
// halves can use (B · their length: a larger clearance proves them just as well). Scratch is
// reused across calls (no allocation once it has grown). Private to the collision module.
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "pickplan/collision/checker.hpp"

namespace pickplan::collision::detail {

class Bisection {
 public:
  using Result = CertifyResult;
  /// Levels a sub-motion with an end at or below zero clearance is still halved before it
  /// goes to the fallback.
  static constexpr int kNarrowLevels = 3;

  /// `bound[k]`: how much term k can shrink along a → b; `skip[k]` (may be null): term k
  /// needs no proof. `clearance(qs, n, cap, skip, out)`: terms of n ≤ 8 states (qs: n·dof)
  /// into out (n rows of `terms`), each at least min(gap, cap) and at most the gap, terms
  /// with skip set not needed (cap, skip: n rows). `fallback(u, v, failed)`: true when it
  /// proves the sub-motion u → v free by other means for the terms set in `failed` (asked for
  /// sub-motions with an end at or below zero clearance, kNarrowLevels levels down, or at the
  /// depth or state limit).
  template <class Clearance, class Fallback>
  Result run(std::span<const double> a, std::span<const double> b, int terms,
             const double* bound, const std::uint8_t* skip, const CertifySettings& s,
             Clearance&& clearance, Fallback&& fallback) {
    Result r;
    r.supported = true;
    dof_ = static_cast<int>(a.size());
    terms_ = terms;
    a_ = a.data(), b_ = b.data();
    bound_ = bound;
    t_.clear(), qs_.clear(), gaps_.clear(), caps_.clear(), skips_.clear();
    level_.clear(), masks_.clear();
    // The whole motion: every term not skipped is open.
    masks_.resize(terms);
    for (int k = 0; k < terms; ++k) masks_[k] = skip && skip[k] ? 0 : 1;
    // The ends: capped at half the bound (two ends at the cap prove the whole motion; one
    // nearer than that needs the halves anyway, whose midpoint caps are half as large again).
    add_state(0.0, 0.5, 0);
    add_state(1.0, 0.5, 0);
    evaluate(0, clearance, r);
    level_.push_back(0), level_.push_back(1), level_.push_back(0);
    double len = 1;
    for (int depth = 0;; ++depth) {
      next_.clear(), next_masks_.clear();
      const int first_new = static_cast<int>(t_.size());
      for (std::size_t k = 0; k < level_.size(); k += 3) {
        const int u = level_[k], v = level_[k + 1], mask = level_[k + 2];
        const int open = static_cast<int>(next_masks_.size());
        next_masks_.resize(next_masks_.size() + terms);
        const int verdict = check(u, v, len, masks_.data() + mask, next_masks_.data() + open);
        if (verdict > 0) {
          next_masks_.resize(open);
          continue;
        }
        // An end at or below zero clearance: halving cannot prove [u, v], but it narrows
        // what the fallback has to decide, for a few levels.
        if ((verdict < 0 && depth >= kNarrowLevels) || depth >= s.max_depth ||
            static_cast<int>(t_.size()) >= s.max_states) {
          const bool proved = fallback(state(u), state(v), next_masks_.data() + open);
          next_masks_.resize(open);
          if (!proved) return r;
          ++r.fallbacks;
          continue;
        }
        const int m = add_state(0.5 * (t_[u] + t_[v]), 0.5 * len, open);
        next_.push_back(u), next_.push_back(m), next_.push_back(open);
        next_.push_back(m), next_.push_back(v), next_.push_back(open);
      }
      if (next_.empty()) {
        r.certified = true;
        return r;
      }
      evaluate(first_new, clearance, r);
      std::swap(level_, next_);
      std::swap(masks_, next_masks_);
      len *= 0.5;
    }
  }

 private:
  std::span<const double> state(int i) const {
    return {qs_.data() + static_cast<std::size_t>(i) * dof_, static_cast<std::size_t>(dof_)};
  }
  // A state at parameter t whose intervals are `half` long, needing the terms open in
  // next_masks_[open ...] (the whole motion's mask in masks_ for the two ends).
  int add_state(double t, double half, int open) {
    t_.push_back(t);
    for (int j = 0; j < dof_; ++j) qs_.push_back(a_[j] + t * (b_[j] - a_[j]));
    const std::uint8_t* need = t_.size() <= 2 ? masks_.data() : next_masks_.data() + open;
    for (int k = 0; k < terms_; ++k) {
      skips_.push_back(need[k] ? 0 : 1);
      // The most a half can use: B·half (what check() asks of both ends together), rounded up
      // (for the ends: B/2, see run()).
      const double c = bound_[k] * half * (1 + 1e-5) + 1e-6;
      caps_.push_back(c < 1e30 ? std::nextafter(static_cast<float>(c),
                                                std::numeric_limits<float>::infinity())
                               : std::numeric_limits<float>::infinity());
    }
    gaps_.resize(t_.size() * terms_);
    return static_cast<int>(t_.size()) - 1;
  }
  template <class Clearance>
  void evaluate(int from, Clearance& clearance, Result& r) {
    const int n = static_cast<int>(t_.size());
    for (int i = from; i < n; i += 8) {
      const int m = n - i < 8 ? n - i : 8;
      const std::size_t row = static_cast<std::size_t>(i) * terms_;
      clearance(qs_.data() + static_cast<std::size_t>(i) * dof_, m, caps_.data() + row,
                skips_.data() + row, gaps_.data() + row);
      r.states += m;
    }
  }
  /// Over the terms open in `mask`: 1 when every one proves [u, v] free; 0 when some do not
  /// (set in `failed`: halve it); -1 when one that does not has an end at or below zero
  /// clearance (halving cannot help).
  int check(int u, int v, double len, const std::uint8_t* mask, std::uint8_t* failed) const {
    const float* gu = gaps_.data() + static_cast<std::size_t>(u) * terms_;
    const float* gv = gaps_.data() + static_cast<std::size_t>(v) * terms_;
    int verdict = 1;
    for (int k = 0; k < terms_; ++k) {
      failed[k] = 0;
      if (!mask[k]) continue;
      // A relative safety margin for the rounding of the bound and of the float clearances.
      const double need = bound_[k] * len * (1 + 1e-6) + 1e-7;
      if (static_cast<double>(gu[k]) + static_cast<double>(gv[k]) > need) continue;
      failed[k] = 1;
      if (!(gu[k] > 0) || !(gv[k] > 0)) verdict = -1;
      if (verdict > 0) verdict = 0;
    }
    return verdict;
  }

  int dof_ = 0, terms_ = 0;
  const double* a_ = nullptr;
  const double* b_ = nullptr;
  const double* bound_ = nullptr;
  std::vector<double> t_, qs_;
  std::vector<float> gaps_, caps_;
  std::vector<std::uint8_t> skips_, masks_, next_masks_;
  std::vector<int> level_, next_;  // intervals: u, v, offset of their open terms in masks_
};

}  // namespace pickplan::collision::detail
