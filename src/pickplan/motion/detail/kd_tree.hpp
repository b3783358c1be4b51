#pragma once
// Nearest neighbours among a planner tree's nodes: an incremental k-d tree over the active
// joints (Euclidean), each node splitting on axis depth mod k at its own coordinate. Nodes
// arrive in random order (sampling-based planners), which keeps the tree shallow enough
// without rebalancing. Nodes can be skipped (removed from a planner tree) without a rebuild.
#include <cstddef>
#include <limits>
#include <vector>

namespace pickplan::motion::detail {

class KdTree {
 public:
  void clear(int dims) {
    k_ = dims;
    pts_.clear();
    left_.clear();
    right_.clear();
    axis_.clear();
  }
  int size() const { return static_cast<int>(left_.size()); }

  /// Adds point `p` (k coordinates) as index size().
  void insert(const double* p) {
    const int id = size();
    pts_.insert(pts_.end(), p, p + k_);
    left_.push_back(-1);
    right_.push_back(-1);
    if (id == 0) {
      axis_.push_back(0);
      return;
    }
    int n = 0, depth = 0;
    for (;;) {
      const int a = axis_[n];
      int& next = p[a] < pts_[static_cast<std::size_t>(n) * k_ + a] ? left_[n] : right_[n];
      ++depth;
      if (next < 0) {
        next = id;
        axis_.push_back(depth % k_);
        return;
      }
      n = next;
    }
  }

  /// Index of the point nearest to q among those `skip(i)` is false for; -1 when none.
  template <class Skip>
  int nearest(const double* q, const Skip& skip) const {
    best_ = -1;
    best_d2_ = std::numeric_limits<double>::infinity();
    if (size() > 0) search(0, q, skip);
    return best_;
  }

 private:
  template <class Skip>
  void search(int n, const double* q, const Skip& skip) const {
    if (n < 0) return;
    const double* p = pts_.data() + static_cast<std::size_t>(n) * k_;
    if (!skip(n)) {
      double d2 = 0;
      for (int j = 0; j < k_; ++j) d2 += (p[j] - q[j]) * (p[j] - q[j]);
      if (d2 < best_d2_) best_d2_ = d2, best_ = n;
    }
    const double diff = q[axis_[n]] - p[axis_[n]];
    search(diff < 0 ? left_[n] : right_[n], q, skip);
    if (diff * diff < best_d2_) search(diff < 0 ? right_[n] : left_[n], q, skip);
  }

  int k_ = 0;
  std::vector<double> pts_;
  std::vector<int> left_, right_, axis_;
  mutable int best_ = -1;
  mutable double best_d2_ = 0;
};

}  // namespace pickplan::motion::detail
