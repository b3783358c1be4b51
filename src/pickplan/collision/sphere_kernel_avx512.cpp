// The sphere-checker kernel built with AVX-512 (F, VL, BW, DQ) on top of AVX2 + FMA: the same
// 8-lane code with 32 vector registers and mask registers; called only when the CPU has all of
// them.
#include "pickplan/collision/detail/sphere_kernel.hpp"

namespace pickplan::collision::detail {
namespace avx512 {
#include "pickplan/collision/detail/sphere_kernel.inl"
}  // namespace avx512

void batch_avx512(const KernelData& d, KernelScratch& w, const double* qs, int n,
                  std::uint8_t* out) {
  avx512::check(d, w, qs, n, out);
}
void fk_avx512(const KernelData& d, KernelScratch& w, const double* qs, int n) {
  avx512::forward_kinematics(d, w, qs, n);
  for (int b = 0; b < d.num_bodies; ++b) {
    w.body_ready[b] = 0;
    avx512::body_spheres(d, w, b);
  }
}

void clearance_avx512(const KernelData& d, KernelScratch& w, const double* qs, int n,
                      const float* cap, const std::uint8_t* skip, float* out) {
  avx512::clearance(d, w, qs, n, cap, skip, out);
}

}  // namespace pickplan::collision::detail
