#pragma once
// A checker that asks the fast, conservative one first and the exact one again for states it
// calls colliding near given anchor configurations (the start and goals): the conservative
// model's margin (up to ~8 mm) otherwise walls in a start or goal that sits close to an
// obstacle. Verdicts stay conservative: a state is free only when the exact checker says so.
#include <cstddef>
#include <vector>

#include "pickplan/collision/checker.hpp"
#include "pickplan/motion/detail/joint_space.hpp"

namespace pickplan::motion::detail {

class RecheckChecker final : public collision::CollisionChecker {
 public:
  RecheckChecker(collision::CollisionChecker& primary, collision::CollisionChecker* exact,
                 const JointSpace& space, double radius)
      : CollisionChecker(primary.dof()),
        primary_(primary),
        exact_(exact),
        space_(space),
        radius_(radius) {}

  void add_anchor(std::span<const double> q) { anchors_.insert(anchors_.end(), q.begin(), q.end()); }
  std::size_t primary_states() const { return primary_states_; }
  std::size_t exact_states() const { return exact_states_; }

 protected:
  bool do_in_collision(std::span<const double> q) override {
    std::uint8_t out = 0;
    do_in_collision_batch(q, std::span<std::uint8_t>(&out, 1));
    return out != 0;
  }
  void do_in_collision_batch(std::span<const double> qs, std::span<std::uint8_t> out) override {
    primary_.in_collision_batch(qs, out);
    primary_states_ += out.size();
    if (!exact_) return;
    const std::size_t n = static_cast<std::size_t>(dof());
    for (std::size_t i = 0; i < out.size(); ++i)
      if (out[i] && near_anchor(qs.data() + i * n)) {
        ++exact_states_;
        out[i] = exact_->in_collision(qs.subspan(i * n, n)) ? 1 : 0;
      }
  }

 private:
  bool near_anchor(const double* q) const {
    const std::size_t n = static_cast<std::size_t>(dof());
    for (std::size_t a = 0; a + n <= anchors_.size(); a += n)
      if (space_.distance(q, anchors_.data() + a) <= radius_) return true;
    return false;
  }

  collision::CollisionChecker& primary_;
  collision::CollisionChecker* exact_;
  const JointSpace& space_;
  double radius_;
  std::vector<double> anchors_;
  std::size_t primary_states_ = 0, exact_states_ = 0;
};

}  // namespace pickplan::motion::detail
