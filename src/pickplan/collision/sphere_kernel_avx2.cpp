// The sphere-checker kernel built with -mavx2 -mfma; called only when the CPU has both.
#include "pickplan/collision/detail/sphere_kernel.hpp"

namespace pickplan::collision::detail {
namespace avx2 {
#include "pickplan/collision/detail/sphere_kernel.inl"
}  // namespace avx2

void batch_avx2(const KernelData& d, KernelScratch& w, const double* qs, int n, std::uint8_t* out) {
  avx2::check(d, w, qs, n, out);
}
void fk_avx2(const KernelData& d, KernelScratch& w, const double* qs, int n) {
  avx2::forward_kinematics(d, w, qs, n);
  for (int b = 0; b < d.num_bodies; ++b) {
    w.body_ready[b] = 0;
    avx2::body_spheres(d, w, b);
  }
}

void clearance_avx2(const KernelData& d, KernelScratch& w, const double* qs, int n,
                    const float* cap, const std::uint8_t* skip, float* out) {
  avx2::clearance(d, w, qs, n, cap, skip, out);
}

}  // namespace pickplan::collision::detail
