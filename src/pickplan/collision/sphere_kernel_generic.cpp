// The sphere-checker kernel for any x86-64 CPU (and any other target).
#include "pickplan/collision/detail/sphere_kernel.hpp"

namespace pickplan::collision::detail {
namespace generic {
#include "pickplan/collision/detail/sphere_kernel.inl"
}  // namespace generic

void batch_generic(const KernelData& d, KernelScratch& w, const double* qs, int n,
                   std::uint8_t* out) {
  generic::check(d, w, qs, n, out);
}
void fk_generic(const KernelData& d, KernelScratch& w, const double* qs, int n) {
  generic::forward_kinematics(d, w, qs, n);
  for (int b = 0; b < d.num_bodies; ++b) {
    w.body_ready[b] = 0;
    generic::body_spheres(d, w, b);
  }
}

void clearance_generic(const KernelData& d, KernelScratch& w, const double* qs, int n,
                       const float* cap, const std::uint8_t* skip, float* out) {
  generic::clearance(d, w, qs, n, cap, skip, out);
}

}  // namespace pickplan::collision::detail
