// u_e(x_r) at several particles per register: FluidSolver::velocity_at's operations lane by
// lane, in its order (coupling_lanes.cpp includes this once per register width, each in
// a namespace defining V (doubles), L (64-bit integers) and kW (lanes)). Rows [lo, hi) with
// hi - lo a multiple of kW; a block with a centre outside the periodic box's inner range in x
// or y goes to the scalar path (velocity_at's wrap, rare: centres are wrapped at couplings).
void velocity_rows(const FluidSolver& fluid, const double* x, const double* y, const double* z, std::size_t lo,
                   std::size_t hi, double* ux, double* uy, double* uz) {
  const FluidGrid& g = fluid.grid();
  const FluidFields& fields = fluid.fields();
  const double* u[3] = {fields.velocity[0].data(), fields.velocity[1].data(), fields.velocity[2].data()};
  double* out[3] = {ux, uy, uz};
  const double inside[2] = {(1.0 - 1e-10) * g.length(0), (1.0 - 1e-10) * g.length(1)};
  const double Lz = g.length(2);
  const auto sy = static_cast<long>(g.stride(1)), sz = static_cast<long>(g.stride(2));
  const long off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
  for (std::size_t r = lo; r < hi; r += kW) {
    V pos[3];
    for (int l = 0; l < kW; ++l) {
      pos[0][l] = x[r + l];
      pos[1][l] = y[r + l];
      pos[2][l] = z[r + l];
    }
    bool wrapped = false;
    for (int e = 0; e < 2; ++e)
      for (int l = 0; l < kW; ++l) wrapped = wrapped || !(pos[e][l] >= 0.0 && pos[e][l] < inside[e]);
    if (wrapped) {
      for (int l = 0; l < kW; ++l) {
        const Vec3 v = fluid.velocity_at({x[r + l], y[r + l], z[r + l]});
        ux[r + l] = v.x;
        uy[r + l] = v.y;
        uz[r + l] = v.z;
      }
      continue;
    }
    const V zero = V{} + 0.0, one = zero + 1.0;
    pos[2] = pos[2] < zero ? zero : (zero + Lz < pos[2] ? zero + Lz : pos[2]);  // std::clamp(z, 0, Lz)
    L node[2][3];
    V weight[2][3];
    for (int e = 0; e < 3; ++e) {
      const V q = pos[e] / g.h(e);
      for (int lattice = 0; lattice < 2; ++lattice) {
        const V t = q - (lattice ? 0.5 : 0.0);
        L i = __builtin_convertvector(t, L);  // truncation, as static_cast<int>
        i += (t < __builtin_convertvector(i, V));  // -1 where t < i: floor
        V f = t - __builtin_convertvector(i, V);
        const long top = g.n(e) - 1, bottom = lattice ? -1 : 0;
        const L above = i > top;
        i = above ? L{} + top : i;
        f = above ? one : f;
        const L below = i < bottom;
        i = below ? L{} + bottom : i;
        f = below ? zero : f;
        node[lattice][e] = i;
        weight[lattice][e] = f;
      }
    }
    for (int d = 0; d < 3; ++d) {
      const int lx = d == 0 ? 0 : 1, ly = d == 1 ? 0 : 1, lz = d == 2 ? 0 : 1;
      const L base = (node[lx][0] + 1) + sy * (node[ly][1] + 1) + sz * (node[lz][2] + 1);  // FluidGrid::index
      const V wx[2] = {one - weight[lx][0], weight[lx][0]};
      const V wy[2] = {one - weight[ly][1], weight[ly][1]};
      const V wz[2] = {one - weight[lz][2], weight[lz][2]};
      V s = zero;
      for (int c = 0; c < 8; ++c) {
        const V wt = wx[c & 1] * wy[(c >> 1) & 1] * wz[(c >> 2) & 1];
        V node_u;
        for (int l = 0; l < kW; ++l) node_u[l] = u[d][base[l] + off[c]];
        s += wt * node_u;
      }
      for (int l = 0; l < kW; ++l) out[d][r + l] = s[l];
    }
  }
}

// di_felice_beta (coupling/drag.hpp) at kW cells per register, its operations lane by lane.
V di_felice_beta_lanes(V a, V slip, V eps, double rho, double eta) {
  const V reynolds = eps * rho * slip * 2.0 * a / eta;
  const V w_over_re = eta / (eps * rho * 2.0 * a);
  V w_over_sqrt_re;
  for (int l = 0; l < kW; ++l) w_over_sqrt_re[l] = std::sqrt(slip[l] * w_over_re[l]);
  const V w_cd = 0.63 * 0.63 * slip + 2.0 * 0.63 * 4.8 * w_over_sqrt_re + 4.8 * 4.8 * w_over_re;
  const V t = 1.5 - fast_math::log_lanes(reynolds) * kInvLn10;
  const V chi_flow = 3.7 - 0.65 * fast_math::exp_lanes(-0.5 * t * t);
  const V chi = reynolds > 0.0 ? chi_flow : V{} + 3.7;  // di_felice_chi's Re <= 0 (and NaN) branch
  const V eps_power = fast_math::exp_lanes((2.0 - chi) * fast_math::log_lanes(eps));
  return M_PI * a * a * 0.5 * rho * w_cd * eps_power;
}

// beta_c(a) of every cell c in [0, n) with holds[c] (others untouched), as di_felice_beta.
void drag_table_rows(double a, const double* slip, const double* eps, const char* holds, std::size_t n, double rho,
                     double eta, double* out) {
  std::size_t c = 0;
  for (; c + kW <= n; c += kW) {
    bool any = false;
    for (int l = 0; l < kW; ++l) any = any || holds[c + l];
    if (!any) continue;
    V s, e;
    for (int l = 0; l < kW; ++l) {
      // Cells without solid get a harmless argument (not stored): keeps the block on the fast path.
      s[l] = holds[c + l] ? slip[c + l] : 1.0;
      e[l] = holds[c + l] ? eps[c + l] : 0.5;
    }
    const V b = di_felice_beta_lanes(V{} + a, s, e, rho, eta);
    for (int l = 0; l < kW; ++l)
      if (holds[c + l]) out[c + l] = b[l];
  }
  for (; c < n; ++c)
    if (holds[c]) out[c] = di_felice_beta(a, slip[c], eps[c], rho, eta);
}
