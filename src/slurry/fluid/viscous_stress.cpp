#include "slurry/fluid/viscous_stress.hpp"

#include "slurry/fluid/boundary_conditions.hpp"
#include "slurry/interactions/pair_forces.hpp"  // packed_pair_lanes: the run's register width

namespace slurry {

namespace {
struct Strides {
  std::size_t s[3];
  double h[3], ih2[3];
  explicit Strides(const FluidGrid& g) {
    for (int d = 0; d < 3; ++d) {
      s[d] = g.stride(d);
      h[d] = g.h(d);
      ih2[d] = 1.0 / (h[d] * h[d]);
    }
  }
};
}  // namespace

// Viscosities on the two faces of the control volume of velocity component d at P along
// direction e: cell-centred values for e == d, edge averages otherwise.
inline void face_viscosities(const std::vector<double>& mu, std::size_t P, int d, int e, std::size_t sd,
                             std::size_t se, double& mp, double& mm) {
  if (e == d) {
    mp = mu[P];
    mm = mu[P - sd];
  } else {
    mp = edge_average(mu, P, sd, se);
    mm = edge_average(mu, P - se, sd, se);
  }
}

void implicit_viscous_term(const FluidGrid& g, int d, const std::vector<double>& mu,
                           const std::vector<double>& u, std::vector<double>& out) {
  const Strides st(g);
  const std::size_t sd = st.s[d];
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
    double L = 0.0;
    for (int e = 0; e < 3; ++e) {
      const std::size_t se = st.s[e];
      double mp, mm;
      face_viscosities(mu, P, d, e, sd, se, mp, mm);
      L += st.ih2[e] * (mp * (u[P + se] - u[P]) - mm * (u[P] - u[P - se]));
    }
    out[P] = L;
  });
}

namespace {

// n consecutive entries of stress_divergence's sum for component d, e1 < e2 the other two
// directions: the same expressions in the same order as the cell-by-cell form (same bits), with
// restrict-qualified pointers (offset to the run's first entry) so that it vectorises.
struct StressRun {
  const double *ud, *vd, *ex, *ue1, *ve1, *ue2, *ve2;
  std::size_t sd, se1, se2;
  double eta, hd, he1, he2;
};

[[gnu::always_inline]] inline void stress_divergence_body(const StressRun& a, double* __restrict out, std::size_t n) {
  const double* __restrict ud = a.ud;
  const double* __restrict vd = a.vd;
  const double* __restrict ex = a.ex;
  const double* __restrict ue1 = a.ue1;
  const double* __restrict ve1 = a.ve1;
  const double* __restrict ue2 = a.ue2;
  const double* __restrict ve2 = a.ve2;
  const std::size_t sd = a.sd, se1 = a.se1, se2 = a.se2;
  const double eta = a.eta, hd = a.hd, he1 = a.he1, he2 = a.he2;
  for (std::size_t i = 0; i < n; ++i) {
    // Normal stress tau_dd at the cells i (above the face) and i - sd (below).
    const double tp = 2.0 * (eta * (vd[i + sd] - vd[i]) + ex[i] * (ud[i + sd] - ud[i])) / hd;
    const std::size_t b = i - sd;
    const double tm = 2.0 * (eta * (vd[b + sd] - vd[b]) + ex[b] * (ud[b + sd] - ud[b])) / hd;
    double div = (tp - tm) / hd;
    // Shear stress tau_de on the +e edge of the d-face Q, at Q = i and Q = i - se; the two
    // directions e written out (one lambda for both made the fluid step ~10% slower: bench
    // cfd-dem-table1, fluid 0.078 -> 0.086 s, session 10).
    {
      const std::size_t q = i, m = i - se1;
      const double gvp = (vd[q + se1] - vd[q]) / he1 + (ve1[q + se1] - ve1[q + se1 - sd]) / hd;
      const double gup = (ud[q + se1] - ud[q]) / he1 + (ue1[q + se1] - ue1[q + se1 - sd]) / hd;
      const double sp = eta * gvp + 0.25 * (ex[q] + ex[q - sd] + ex[q + se1] + ex[q - sd + se1]) * gup;
      const double gvm = (vd[m + se1] - vd[m]) / he1 + (ve1[m + se1] - ve1[m + se1 - sd]) / hd;
      const double gum = (ud[m + se1] - ud[m]) / he1 + (ue1[m + se1] - ue1[m + se1 - sd]) / hd;
      const double sm = eta * gvm + 0.25 * (ex[m] + ex[m - sd] + ex[m + se1] + ex[m - sd + se1]) * gum;
      div += (sp - sm) / he1;
    }
    {
      const std::size_t q = i, m = i - se2;
      const double gvp = (vd[q + se2] - vd[q]) / he2 + (ve2[q + se2] - ve2[q + se2 - sd]) / hd;
      const double gup = (ud[q + se2] - ud[q]) / he2 + (ue2[q + se2] - ue2[q + se2 - sd]) / hd;
      const double sp = eta * gvp + 0.25 * (ex[q] + ex[q - sd] + ex[q + se2] + ex[q - sd + se2]) * gup;
      const double gvm = (vd[m + se2] - vd[m]) / he2 + (ve2[m + se2] - ve2[m + se2 - sd]) / hd;
      const double gum = (ud[m + se2] - ud[m]) / he2 + (ue2[m + se2] - ue2[m + se2 - sd]) / hd;
      const double sm = eta * gvm + 0.25 * (ex[m] + ex[m - sd] + ex[m + se2] + ex[m - sd + se2]) * gum;
      div += (sp - sm) / he2;
    }
    out[i] = div;
  }
}

// The loop at the run's register width (packed_pair_lanes: SLURRY_SIMD, or the widest the CPU
// has), compiled for SSE2, AVX2 and AVX-512; the same operations lane by lane (built with
// -ffp-contract=off: no fused multiply-add), so the same bits at every width. Why: the loop is
// bound by its 21 divisions per entry, which wider registers take several at a time (Table I
// bench: the effective stress divergence 0.12 -> 0.07 ms per coupling; docs/performance.md,
// session 12).
void stress_divergence_run_2(const StressRun& a, double* __restrict out, std::size_t n) {
  stress_divergence_body(a, out, n);
}
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) void stress_divergence_run_4(const StressRun& a, double* __restrict out,
                                                             std::size_t n) {
  stress_divergence_body(a, out, n);
}
__attribute__((target("avx512f,avx512dq,prefer-vector-width=512"))) void stress_divergence_run_8(
    const StressRun& a, double* __restrict out, std::size_t n) {
  stress_divergence_body(a, out, n);
}
#endif
void stress_divergence_run(const StressRun& a, double* __restrict out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  const int lanes = packed_pair_lanes();
  if (lanes == 8) return stress_divergence_run_8(a, out, n);
  if (lanes == 4) return stress_divergence_run_4(a, out, n);
#endif
  stress_divergence_run_2(a, out, n);
}

}  // namespace

// Along whole layers (the x-halo entries between a layer's rows ride along and get values of no
// meaning, as in apply_negative_poisson; their stencils stay inside the storage).
void stress_divergence(const FluidGrid& g, int d, double eta_e, const std::vector<double>& ex,
                       const FaceVector& u, const FaceVector& v, std::vector<double>& out) {
  const Strides st(g);
  const int e1 = d == 0 ? 1 : 0, e2 = d == 2 ? 1 : 2;
  const std::size_t first = g.index(0, 0, 0), span = g.index(g.nx() - 1, g.ny() - 1, 0) - first + 1;
  const std::size_t sz = st.s[2];
  g.for_layers(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int k) {
    const std::size_t P = first + sz * static_cast<std::size_t>(k);
    const StressRun run{u[d].data() + P,  v[d].data() + P, ex.data() + P, u[e1].data() + P, v[e1].data() + P,
                        u[e2].data() + P, v[e2].data() + P, st.s[d], st.s[e1], st.s[e2], eta_e, st.h[d],
                        st.h[e1],          st.h[e2]};
    stress_divergence_run(run, out.data() + P, span);
  });
}

void apply_momentum_operator(const FluidGrid& g, int d, const std::vector<double>& mu,
                             const std::vector<double>& a, std::vector<double>& p, std::vector<double>& q) {
  fill_velocity_halo(g, d, p, 0.0, 0.0);
  implicit_viscous_term(g, d, mu, p, q);
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d),
             [&](int, int, int, std::size_t P) { q[P] = a[P] * p[P] - q[P]; });
}

void momentum_face_viscosities(const FluidGrid& g, int d, const std::vector<double>& mu, FaceVector& kf) {
  const std::size_t n = g.storage_size(), sd = g.stride(d);
  for (int e = 0; e < 3; ++e) {
    if (e == d) {
      kf[e].clear();
      continue;
    }
    const std::size_t se = g.stride(e);
    kf[e].resize(n);
    double* __restrict out = kf[e].data();
    const double* __restrict m = mu.data();
    // edge_average(mu, P, sd, se) wherever its four cells are in the storage.
    for (std::size_t P = sd; P + se < n; ++P) out[P] = 0.25 * (m[P] + m[P - sd] + m[P + se] + m[P - sd + se]);
  }
}

namespace {

// n consecutive entries of L_d(p) (a == nullptr) or a p - L_d(p): implicit_viscous_term's sum,
// term by term, with the face viscosities read from k[e] (k[d] = mu_eff).
template <bool WithA>
void momentum_run(double* __restrict q, const double* __restrict p, const double* __restrict a,
                  const double* __restrict kx, const double* __restrict ky, const double* __restrict kz,
                  std::size_t sy, std::size_t sz, const double ih2[3], std::size_t n) {
  const double ihx = ih2[0], ihy = ih2[1], ihz = ih2[2];
  for (std::size_t i = 0; i < n; ++i) {
    const double pc = p[i];
    double L = 0.0;
    L += ihx * (kx[i] * (p[i + 1] - pc) - kx[i - 1] * (pc - p[i - 1]));
    L += ihy * (ky[i] * (p[i + sy] - pc) - ky[i - sy] * (pc - p[i - sy]));
    L += ihz * (kz[i] * (p[i + sz] - pc) - kz[i - sz] * (pc - p[i - sz]));
    if constexpr (WithA)
      q[i] = a[i] * pc - L;
    else
      q[i] = L;
  }
}

template <bool WithA>
void momentum_layers(const FluidGrid& g, int d, const std::vector<double>& mu, const FaceVector& kf,
                     const double* a, const std::vector<double>& p, std::vector<double>& q) {
  const Strides st(g);
  const double* k[3];
  for (int e = 0; e < 3; ++e) k[e] = e == d ? mu.data() : kf[e].data();
  const std::size_t sy = st.s[1], sz = st.s[2];
  const std::size_t first = g.index(0, 0, 0), span = g.index(g.nx() - 1, g.ny() - 1, 0) - first + 1;
  const int kb = velocity_k_begin(g, d), ke = velocity_k_end(g, d);
  g.for_layers(kb, ke, [&](int layer) {
    const std::size_t P = first + sz * static_cast<std::size_t>(layer);
    momentum_run<WithA>(q.data() + P, p.data() + P, WithA ? a + P : nullptr, k[0] + P, k[1] + P, k[2] + P, sy, sz,
                        st.ih2, span);
  });
}

}  // namespace

void implicit_viscous_term(const FluidGrid& g, int d, const std::vector<double>& mu, const FaceVector& kf,
                           const std::vector<double>& u, std::vector<double>& out) {
  momentum_layers<false>(g, d, mu, kf, nullptr, u, out);
}

void apply_momentum_operator(const FluidGrid& g, int d, const std::vector<double>& mu, const FaceVector& kf,
                             const std::vector<double>& a, std::vector<double>& p, std::vector<double>& q) {
  fill_velocity_halo(g, d, p, 0.0, 0.0);
  momentum_layers<true>(g, d, mu, kf, a.data(), p, q);
}

void momentum_inverse_diagonal(const FluidGrid& g, int d, const std::vector<double>& mu,
                               const std::vector<double>& a, std::vector<double>& inv_diag) {
  const Strides st(g);
  const std::size_t sd = st.s[d];
  const int nz = g.nz();
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int k, std::size_t P) {
    double diag = a[P];
    for (int e = 0; e < 3; ++e) {
      const std::size_t se = st.s[e];
      double mp, mm;
      face_viscosities(mu, P, d, e, sd, se, mp, mm);
      // Mirrored ghost of a tangential component: the wall-side coefficient counts twice.
      if (e == 2 && d < 2) {
        if (k == 0 && g.bottom_wall()) mm *= 2.0;
        if (k == nz - 1 && g.top_wall()) mp *= 2.0;
      }
      diag += st.ih2[e] * (mp + mm);
    }
    inv_diag[P] = 1.0 / diag;
  });
}

void add_wall_velocity_terms(const FluidGrid& g, int d, const std::vector<double>& mu, double bottom,
                             double top, std::vector<double>& rhs) {
  if (d == 2) return;
  const Strides st(g);
  const std::size_t sd = st.s[d], sz = st.s[2];
  const int nz = g.nz();
  if (g.bottom_wall())
    g.for_each(0, 1, [&](int, int, int, std::size_t P) {
      rhs[P] += 2.0 * edge_average(mu, P - sz, sd, sz) * bottom * st.ih2[2];
    });
  if (g.top_wall())
    g.for_each(nz - 1, nz, [&](int, int, int, std::size_t P) {
      rhs[P] += 2.0 * edge_average(mu, P, sd, sz) * top * st.ih2[2];
    });
}

double wall_shear_stress(const FluidGrid& g, int d, bool top, double eta_e, const std::vector<double>& ex,
                         const FaceVector& u, const FaceVector& v) {
  const Strides st(g);
  const std::size_t sd = st.s[d], sz = st.s[2];
  const int k = top ? g.nz() - 1 : 0;
  // Only the bricks holding the wall sum their layer; every brick takes part in the reduction.
  const int k_end = (top ? g.top_wall() : g.bottom_wall()) ? k + 1 : k;
  const double hz = st.h[2], hd = st.h[d];
  const double total = g.sum(k, k_end, [&](int, int, int, std::size_t P0) {
    const std::size_t P = top ? P0 : P0 - sz;  // the face below the wall edge
    const double gv = (v[d][P + sz] - v[d][P]) / hz + (v[2][P + sz] - v[2][P + sz - sd]) / hd;
    const double gu = (u[d][P + sz] - u[d][P]) / hz + (u[2][P + sz] - u[2][P + sz - sd]) / hd;
    return eta_e * gv + edge_average(ex, P, sd, sz) * gu;
  });
  return total / (static_cast<double>(g.n_whole(0)) * g.n_whole(1));  // the whole wall's faces
}

void momentum_inverse_diagonal(const FluidGrid& g, int d, const std::vector<double>& mu, const FaceVector& kf,
                               const std::vector<double>& a, std::vector<double>& inv_diag) {
  const Strides st(g);
  const int nz = g.nz();
  const double* k[3];
  for (int e = 0; e < 3; ++e) k[e] = e == d ? mu.data() : kf[e].data();
  const bool tangential = d < 2, bottom = g.bottom_wall(), top = g.top_wall();
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int layer, std::size_t P) {
    double diag = a[P];
    for (int e = 0; e < 3; ++e) {
      double mp = k[e][P], mm = k[e][P - st.s[e]];
      // Mirrored ghost of a tangential component: the wall-side coefficient counts twice.
      if (e == 2 && tangential) {
        if (layer == 0 && bottom) mm *= 2.0;
        if (layer == nz - 1 && top) mp *= 2.0;
      }
      diag += st.ih2[e] * (mp + mm);
    }
    inv_diag[P] = 1.0 / diag;
  });
}

}  // namespace slurry
