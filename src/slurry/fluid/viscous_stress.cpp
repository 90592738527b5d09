#include "slurry/fluid/viscous_stress.hpp"

#include "slurry/fluid/boundary_conditions.hpp"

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

void stress_divergence(const FluidGrid& g, int d, double eta_e, const std::vector<double>& ex,
                       const FaceVector& u, const FaceVector& v, std::vector<double>& out) {
  const Strides st(g);
  const std::size_t sd = st.s[d];
  const double hd = st.h[d];
  const std::vector<double>& ud = u[d];
  const std::vector<double>& vd = v[d];
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
    // Normal stress tau_dd at the cells P (above the face) and P - e_d (below).
    auto tau_dd = [&](std::size_t Q) {
      return 2.0 * (eta_e * (vd[Q + sd] - vd[Q]) + ex[Q] * (ud[Q + sd] - ud[Q])) / hd;
    };
    double div = (tau_dd(P) - tau_dd(P - sd)) / hd;
    for (int e = 0; e < 3; ++e) {
      if (e == d) continue;
      const std::size_t se = st.s[e];
      const double he = st.h[e];
      const std::vector<double>& ue = u[e];
      const std::vector<double>& ve = v[e];
      // Shear stress tau_de on the +e edge of the d-face Q.
      auto tau_de = [&](std::size_t Q) {
        const double gv = (vd[Q + se] - vd[Q]) / he + (ve[Q + se] - ve[Q + se - sd]) / hd;
        const double gu = (ud[Q + se] - ud[Q]) / he + (ue[Q + se] - ue[Q + se - sd]) / hd;
        return eta_e * gv + edge_average(ex, Q, sd, se) * gu;
      };
      div += (tau_de(P) - tau_de(P - se)) / he;
    }
    out[P] = div;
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
#pragma omp parallel for schedule(static) if (g.parallel())
  for (int layer = kb; layer < ke; ++layer) {
    const std::size_t P = first + sz * static_cast<std::size_t>(layer);
    momentum_run<WithA>(q.data() + P, p.data() + P, WithA ? a + P : nullptr, k[0] + P, k[1] + P, k[2] + P, sy, sz,
                        st.ih2, span);
  }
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

}  // namespace slurry
