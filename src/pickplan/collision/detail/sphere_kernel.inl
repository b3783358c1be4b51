// The sphere-checker kernel, included by sphere_kernel_generic.cpp and
// sphere_kernel_avx2.cpp (compiled with -mavx2 -mfma) inside a namespace of their own.
// Only builtins and own static functions here: no library inline functions, so the AVX2
// copy can never be linked in place of the generic one.
// Lane loops `for (l < W)` are written for the compiler to vectorise across configurations.

namespace {

constexpr int W = kLanes;

inline float kmax(float a, float b) { return a > b ? a : b; }
inline float kabs(float a) { return a < 0 ? -a : a; }

// sin and cos of x (|x| < 1e5) with Cephes-style minimax polynomials after reduction by
// π/2 (three-part Cody–Waite). Error about 1e-7, branch-free.
inline void sincos_lanes(const float* x, float* s, float* c) {
  for (int l = 0; l < W; ++l) {
    const float t = x[l] * 0.636619772367581343f;
    const float kf = (t + 12582912.0f) - 12582912.0f;  // round to nearest integer
    const int k = static_cast<int>(kf);
    float r = x[l] - kf * 1.5703125f;
    r = r - kf * 4.837512969970703125e-4f;
    r = r - kf * 7.54978995489188216e-8f;
    const float z = r * r;
    const float sp =
        r + r * z * (-1.6666654611e-1f + z * (8.3321608736e-3f + z * -1.9515295891e-4f));
    const float cp =
        1.0f - 0.5f * z +
        z * z * (4.166664568298827e-2f + z * (-1.388731625493765e-3f + z * 2.443315711809948e-5f));
    const bool swap = (k & 1) != 0;
    float sv = swap ? cp : sp;
    float cv = swap ? sp : cp;
    sv = (k & 2) ? -sv : sv;
    cv = ((k + 1) & 2) ? -cv : cv;
    s[l] = sv;
    c[l] = cv;
  }
}

void forward_kinematics(const KernelData& d, KernelScratch& w, const double* qs, int n) {
  float* LR = w.link_R;
  float* Lt = w.link_t;
  {
    float* R = LR + d.root * 9 * W;
    float* t = Lt + d.root * 3 * W;
    for (int e = 0; e < 9; ++e)
      for (int l = 0; l < W; ++l) R[e * W + l] = (e % 4 == 0) ? 1.0f : 0.0f;
    for (int e = 0; e < 3; ++e)
      for (int l = 0; l < W; ++l) t[e * W + l] = 0.0f;
  }
  alignas(32) float M[9 * W];
  alignas(32) float tm[3 * W];
  alignas(32) float ang[W], s[W], c[W];
  for (int j = 0; j < d.num_joints; ++j) {
    const KJoint& J = d.joints[j];
    if (J.type != 0) {
      for (int l = 0; l < W; ++l) {
        const int src = l < n ? l : n - 1;
        ang[l] = static_cast<float>(J.multiplier * qs[src * d.dof + J.q] + J.offset);
      }
    }
    if (J.type == 1) {
      sincos_lanes(ang, s, c);
      const float ax = J.axis[0], ay = J.axis[1], az = J.axis[2];
      for (int l = 0; l < W; ++l) {
        const float C = 1.0f - c[l];
        const float S = s[l];
        const float m[9] = {c[l] + ax * ax * C,   ax * ay * C - az * S, ax * az * C + ay * S,
                            ay * ax * C + az * S, c[l] + ay * ay * C,   ay * az * C - ax * S,
                            az * ax * C - ay * S, az * ay * C + ax * S, c[l] + az * az * C};
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k)
            M[(r * 3 + k) * W + l] =
                J.R[r * 3] * m[k] + J.R[r * 3 + 1] * m[3 + k] + J.R[r * 3 + 2] * m[6 + k];
        for (int r = 0; r < 3; ++r) tm[r * W + l] = J.t[r];
      }
    } else {
      for (int l = 0; l < W; ++l) {
        for (int e = 0; e < 9; ++e) M[e * W + l] = J.R[e];
        for (int r = 0; r < 3; ++r) {
          float v = J.t[r];
          if (J.type == 2)
            v += ang[l] *
                 (J.R[r * 3] * J.axis[0] + J.R[r * 3 + 1] * J.axis[1] + J.R[r * 3 + 2] * J.axis[2]);
          tm[r * W + l] = v;
        }
      }
    }
    const float* PR = LR + J.parent * 9 * W;
    const float* Pt = Lt + J.parent * 3 * W;
    float* CR = LR + J.child * 9 * W;
    float* Ct = Lt + J.child * 3 * W;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < W; ++l)
          CR[(r * 3 + k) * W + l] = PR[(r * 3) * W + l] * M[k * W + l] +
                                    PR[(r * 3 + 1) * W + l] * M[(3 + k) * W + l] +
                                    PR[(r * 3 + 2) * W + l] * M[(6 + k) * W + l];
      for (int l = 0; l < W; ++l)
        Ct[r * W + l] = PR[(r * 3) * W + l] * tm[l] + PR[(r * 3 + 1) * W + l] * tm[W + l] +
                        PR[(r * 3 + 2) * W + l] * tm[2 * W + l] + Pt[r * W + l];
    }
  }
}

// World position of a link-frame point for all lanes.
inline void to_world(const KernelScratch& w, int link, float x, float y, float z, float* out) {
  const float* R = w.link_R + link * 9 * W;
  const float* t = w.link_t + link * 3 * W;
  for (int r = 0; r < 3; ++r)
    for (int l = 0; l < W; ++l)
      out[r * W + l] = R[(r * 3) * W + l] * x + R[(r * 3 + 1) * W + l] * y +
                       R[(r * 3 + 2) * W + l] * z + t[r * W + l];
}

void body_groups(const KernelData& d, KernelScratch& w, int b) {
  if (w.body_ready[b]) return;
  const KBody& B = d.bodies[b];
  for (int g = B.begin; g < B.end; ++g) {
    const KGroup& G = d.groups[g];
    to_world(w, B.link, G.bc[0], G.bc[1], G.bc[2], w.group_c + g * 3 * W);
    w.group_ready[g] = 0;
  }
  w.body_ready[b] = 1;
}

void group_spheres(const KernelData& d, KernelScratch& w, int link, int g) {
  if (w.group_ready[g]) return;
  const KGroup& G = d.groups[g];
  for (int s = G.begin; s < G.end; ++s)
    to_world(w, link, d.sx[s], d.sy[s], d.sz[s], w.sphere_w + s * 3 * W);
  w.group_ready[g] = 1;
}

void body_spheres(const KernelData& d, KernelScratch& w, int b) {
  body_groups(d, w, b);
  for (int g = d.bodies[b].begin; g < d.bodies[b].end; ++g)
    group_spheres(d, w, d.bodies[b].link, g);
}

// hit[l] = sphere (p[.][l], r) meets obstacle o.
inline void sphere_vs_obstacle(const float* p, const float* r, const KObstacle& o, int* hit) {
  if (o.kind == 3) {
    for (int l = 0; l < W; ++l) {
      const float dx = p[l] - o.c[0], dy = p[W + l] - o.c[1], dz = p[2 * W + l] - o.c[2];
      const float rr = r[l] + o.r;
      hit[l] = dx * dx + dy * dy + dz * dz <= rr * rr;
    }
    return;
  }
  for (int l = 0; l < W; ++l) {
    const float dx = p[l] - o.c[0], dy = p[W + l] - o.c[1], dz = p[2 * W + l] - o.c[2];
    const float x = o.Rt[0] * dx + o.Rt[1] * dy + o.Rt[2] * dz;
    const float y = o.Rt[3] * dx + o.Rt[4] * dy + o.Rt[5] * dz;
    const float z = o.Rt[6] * dx + o.Rt[7] * dy + o.Rt[8] * dz;
    float d2;
    float rr = r[l];
    if (o.kind == 0) {
      const float ex = kmax(kabs(x) - o.h[0], 0.0f);
      const float ey = kmax(kabs(y) - o.h[1], 0.0f);
      const float ez = kmax(kabs(z) - o.h[2], 0.0f);
      d2 = ex * ex + ey * ey + ez * ez;
    } else if (o.kind == 1) {
      const float er = kmax(__builtin_sqrtf(x * x + y * y) - o.h[0], 0.0f);
      const float ez = kmax(kabs(z) - o.h[2], 0.0f);
      d2 = er * er + ez * ez;
    } else {
      const float ez = kmax(kabs(z) - o.h[2], 0.0f);
      d2 = x * x + y * y + ez * ez;
      rr += o.h[0];
    }
    hit[l] = d2 <= rr * rr;
  }
}

inline bool all_set(const int* m, int n) {
  int a = 1;
  for (int l = 0; l < n; ++l) a &= m[l] != 0;
  return a != 0;
}

void check(const KernelData& d, KernelScratch& w, const double* qs, int n, std::uint8_t* out) {
  forward_kinematics(d, w, qs, n);
  alignas(32) int coll[W] = {};
  alignas(32) int mask[W], hit[W];
  alignas(32) float rad[W];
  for (int b = 0; b < d.num_bodies; ++b) {
    w.body_ready[b] = 0;
    const KBody& B = d.bodies[b];
    to_world(w, B.link, B.bc[0], B.bc[1], B.bc[2], w.body_c + b * 3 * W);
  }
  auto finish = [&] {
    for (int l = 0; l < n; ++l) out[l] = coll[l] ? 1 : 0;
  };
  // Environment.
  for (int b = 0; b < d.num_bodies; ++b) {
    const KBody& B = d.bodies[b];
    for (int l = 0; l < W; ++l) rad[l] = B.br;
    const float* bc = w.body_c + b * 3 * W;
    for (int o = 0; o < d.num_obstacles; ++o) {
      const KObstacle& O = d.obstacles[o];
      // Cheap sphere-vs-bounding-sphere cull, then the body's bounding sphere vs the shape.
      int any = 0;
      for (int l = 0; l < W; ++l) {
        const float dx = bc[l] - O.bc[0], dy = bc[W + l] - O.bc[1], dz = bc[2 * W + l] - O.bc[2];
        const float rr = B.br + O.br;
        any |= (dx * dx + dy * dy + dz * dz <= rr * rr) & !coll[l];
      }
      if (!any) continue;
      sphere_vs_obstacle(bc, rad, O, mask);
      any = 0;
      for (int l = 0; l < W; ++l) any |= mask[l] & !coll[l];
      if (!any) continue;
      body_groups(d, w, b);
      for (int g = B.begin; g < B.end; ++g) {
        const KGroup& G = d.groups[g];
        alignas(32) float rg[W];
        alignas(32) int gm[W];
        for (int l = 0; l < W; ++l) rg[l] = G.br;
        sphere_vs_obstacle(w.group_c + g * 3 * W, rg, O, gm);
        int gany = 0;
        for (int l = 0; l < W; ++l) {
          gm[l] &= mask[l] & !coll[l];
          gany |= gm[l];
        }
        if (!gany) continue;
        group_spheres(d, w, B.link, g);
        for (int s = G.begin; s < G.end; ++s) {
          alignas(32) float rs[W];
          for (int l = 0; l < W; ++l) rs[l] = d.sr[s];
          sphere_vs_obstacle(w.sphere_w + s * 3 * W, rs, O, hit);
          for (int l = 0; l < W; ++l) coll[l] |= hit[l] & gm[l];
        }
      }
      if (all_set(coll, n)) return finish();
    }
  }
  // Self collision.
  for (int p = 0; p < d.num_pairs; ++p) {
    const int a = d.pairs[2 * p], b = d.pairs[2 * p + 1];
    const KBody& A = d.bodies[a];
    const KBody& B = d.bodies[b];
    const float* ca = w.body_c + a * 3 * W;
    const float* cb = w.body_c + b * 3 * W;
    int any = 0;
    for (int l = 0; l < W; ++l) {
      const float dx = ca[l] - cb[l], dy = ca[W + l] - cb[W + l],
                  dz = ca[2 * W + l] - cb[2 * W + l];
      const float rr = A.br + B.br;
      mask[l] = (dx * dx + dy * dy + dz * dz <= rr * rr) & !coll[l];
      any |= mask[l];
    }
    if (!any) continue;
    body_groups(d, w, a);
    body_groups(d, w, b);
    for (int ga = A.begin; ga < A.end; ++ga) {
      const KGroup& GA = d.groups[ga];
      const float* pa = w.group_c + ga * 3 * W;
      for (int gb = B.begin; gb < B.end; ++gb) {
        const KGroup& GB = d.groups[gb];
        const float* pb = w.group_c + gb * 3 * W;
        alignas(32) int gm[W];
        int gany = 0;
        const float rg = GA.br + GB.br;
        for (int l = 0; l < W; ++l) {
          const float dx = pa[l] - pb[l], dy = pa[W + l] - pb[W + l],
                      dz = pa[2 * W + l] - pb[2 * W + l];
          gm[l] = (dx * dx + dy * dy + dz * dz <= rg * rg) & mask[l] & !coll[l];
          gany |= gm[l];
        }
        if (!gany) continue;
        group_spheres(d, w, A.link, ga);
        group_spheres(d, w, B.link, gb);
        for (int i = GA.begin; i < GA.end; ++i) {
          const float* pi = w.sphere_w + i * 3 * W;
          for (int k = GB.begin; k < GB.end; ++k) {
            const float* pk = w.sphere_w + k * 3 * W;
            const float rr = d.sr[i] + d.sr[k];
            for (int l = 0; l < W; ++l) {
              const float dx = pi[l] - pk[l], dy = pi[W + l] - pk[W + l],
                          dz = pi[2 * W + l] - pk[2 * W + l];
              coll[l] |= (dx * dx + dy * dy + dz * dz <= rr * rr) & gm[l];
            }
          }
        }
      }
    }
    if (all_set(coll, n)) return finish();
  }
  finish();
}

}  // namespace
