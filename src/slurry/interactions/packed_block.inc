// Stages 2 to 4 of the packed pair pass (interactions/pair_forces.cpp, "The packed pass") on a
// block's pairs, kW pairs per register; results in the block's f_*, tr_*, ts_*.
//
// Included by pair_forces.cpp once per register width, each time inside a namespace that defines
// the lane vocabulary below (no include guard on purpose): kW = 2 with SSE2, which every x86-64
// CPU has, kW = 4 under `#pragma GCC target("avx2")` and kW = 8 under target("avx512f,avx512dq"),
// the widest the CPU has chosen at run time (packed_pair_lanes; docs/performance.md, "Issue 7,
// seventh pass"). Every lane does the one-loop pass's operations in the same order at every width
// (core/simd2.hpp: addpd/vaddpd, mulpd/vmulpd, divpd/vdivpd, sqrtpd/vsqrtpd are the scalar
// operations lane by lane; pair_forces.cpp is built with -ffp-contract=off, so no fused
// multiply-add is formed where AVX-512F or -march=native has them), so the forces are the same
// bits at every width and in the one loop.
//
// The vocabulary: vd (kW doubles), vi (kW lane masks, all ones or zero), kW, kAllLanes; load /
// store (kW doubles, 8 * kW-byte aligned); gather(a, idx) = {a[idx[0]], ..., a[idx[kW-1]]};
// gather_member(vec3s, idx, &Vec3::x); keep(x, m) (x where m, +0.0 elsewhere); lanes(m) (bit l set
// when lane l is); sqrt_lanes; KindLanes kind_lanes(kinds) and kinds(table, k) = {table[kinds[0]],
// ...}: one constant of each lane's species pair (KindTable).
//
// Each stage is its own loop with few live values: one loop for the whole model needs far more
// than 16 registers and spills (about a third of its instructions in a first version of this
// pass).
// Contact, Eqs. (26)-(31), on all lanes at once: contact_force's operations in its order
// (interactions/contact.hpp; a * b = b * a and a + b = b + a exactly), its two branches as
// selects, so each touching lane gets contact_force's bits. (Per lane, its sliding test and the
// touching test were branches the CPU could not predict, and its square root and divisions one
// long dependency chain per contact.) The other lanes' results are not used.
struct ContactLanes {
  vd fx, fy, fz, trx, tr_y, trz, tsx, tsy, tsz;  // force on r, torques on r and s
  vd sx, sy, sz;                                  // the updated tangential spring (Eq. 28)
};
inline ContactLanes contact_lanes(const PairBlock& b, const PackedPass& s, int p, const KindLanes& kl) {
  const KindTable& kt = *s.kinds;
  const std::uint32_t* ip = b.i + p;
  const std::uint32_t* jp = b.j + p;
  const vd kx = load(b.kx + p), ky = load(b.ky + p), kz = load(b.kz + p), h = load(b.h + p);
  const vd ar = gather(s.radius, ip), as = gather(s.radius, jp);
  // Eq. (30): u = v_rel + (a_r w_r + a_s w_s) x k; Eq. (31): u_n = u.k, u_t = u - u_n k.
  const vd ax = ar * gather(s.pwx, ip) + as * gather(s.pwx, jp);
  const vd ay = ar * gather(s.pwy, ip) + as * gather(s.pwy, jp);
  const vd az = ar * gather(s.pwz, ip) + as * gather(s.pwz, jp);
  const vd ux = load(b.vx + p) + (ay * kz - az * ky);
  const vd uy = load(b.vy + p) + (az * kx - ax * kz);
  const vd uz = load(b.vz + p) + (ax * ky - ay * kx);
  const vd un = ux * kx + uy * ky + uz * kz;
  const vd utx = ux - un * kx, uty = uy - un * ky, utz = uz - un * kz;
  // Eq. (27).
  const vd fn = kinds(kt.k_n, kl) * (kinds(kt.contact_gap, kl) - h) + kinds(kt.gamma_n, kl) * un;
  const vd mfn = -fn;
  // Eq. (28): the stored spring rotated into the tangent plane (its length kept), this step's
  // slip added, capped at mu |F_n|.
  vd sx = gather(s.hist.sx, b.q + p), sy = gather(s.hist.sy, b.q + p), sz = gather(s.hist.sz, b.q + p);
  const vd s2_old = sx * sx + sy * sy + sz * sz;
  const vd sk = sx * kx + sy * ky + sz * kz;
  sx = sx - sk * kx;
  sy = sy - sk * ky;
  sz = sz - sk * kz;
  const vd s2_new = sx * sx + sy * sy + sz * sz;
  const vi rescale = (s2_new > 0.0) & (s2_new != s2_old);
  const vd keep_length = sqrt_lanes(s2_old / s2_new);
  sx = rescale ? sx * keep_length : sx;
  sy = rescale ? sy * keep_length : sy;
  sz = rescale ? sz * keep_length : sz;
  sx = sx + s.dt * utx;
  sy = sy + s.dt * uty;
  sz = sz + s.dt * utz;
  const vd k_t = kinds(kt.k_t, kl);
  const vd mkt = -k_t;
  vd Fx = mkt * sx, Fy = mkt * sy, Fz = mkt * sz;
  const vd ft = sqrt_lanes(Fx * Fx + Fy * Fy + Fz * Fz);
  const vd abs_fn = (vd)((vi)fn & 0x7fffffffffffffffll);
  const vd fmax = kinds(kt.friction, kl) * abs_fn;
  const vi sliding = ft > fmax;  // the spring is truncated to the Coulomb limit
  const vd cap = fmax / ft;
  Fx = sliding ? Fx * cap : Fx;
  Fy = sliding ? Fy * cap : Fy;
  Fz = sliding ? Fz * cap : Fz;
  const vd minv_kt = -(1.0 / k_t);
  sx = sliding ? minv_kt * Fx : sx;
  sy = sliding ? minv_kt * Fy : sy;
  sz = sliding ? minv_kt * Fz : sz;
  // F_r = F_n + F_t; T_r = a_r k x F_t, T_s = a_s k x F_t (Eq. 29).
  const vd cx = ky * Fz - kz * Fy, cy = kz * Fx - kx * Fz, cz = kx * Fy - ky * Fx;
  return {mfn * kx + Fx, mfn * ky + Fy, mfn * kz + Fz, ar * cx, ar * cy, ar * cz, as * cx, as * cy, as * cz,
          sx, sy, sz};
}

inline void evaluate_block(PairBlock& b, const PackedPass& s) {
  const int n = b.count;
  const int n_lanes = (n + kW - 1) / kW * kW;
  for (int k = n; k < n_lanes; ++k) {  // pad lanes: copies of the last pair (results unused, history untouched)
    b.dx[k] = b.dx[n - 1]; b.dy[k] = b.dy[n - 1]; b.dz[k] = b.dz[n - 1];
    b.dist2[k] = b.dist2[n - 1]; b.zs[k] = b.zs[n - 1];
    b.q[k] = b.q[n - 1]; b.i[k] = b.i[n - 1]; b.j[k] = b.j[n - 1]; b.kind[k] = b.kind[n - 1];
  }
  const KindTable& kt = *s.kinds;
  const double* __restrict radius = s.radius;
// One constant of the lanes' species pairs.
#define SLURRY_LANES(field) kinds(kt.field, kl)
  // Stage 2: the unit vector k (r to s), the gap h = |d| - a_r - a_s, the regularised gap
  // max(h, h_min) of Eq. (15)'s resistances, xi = 2 hr / (a_r + a_s) (to log_term for stage 3),
  // and v_rel = u_r - u_s with the Lees-Edwards image's velocity.
  for (int p = 0; p < n_lanes; p += kW) {
    const KindLanes kl = kind_lanes(b.kind + p);
    const std::uint32_t* ip = b.i + p;
    const std::uint32_t* jp = b.j + p;
    const vd dist = sqrt_lanes(load(b.dist2 + p));
    const vd inv = 1.0 / dist;  // one division, not three
    store(b.kx + p, load(b.dx + p) * inv);
    store(b.ky + p, load(b.dy + p) * inv);
    store(b.kz + p, load(b.dz + p) * inv);
    const vd h = dist - gather(radius, ip) - gather(radius, jp);
    const vd inner = SLURRY_LANES(inner);
    const vd hr = h < inner ? inner : h;  // std::max(h, inner)
    store(b.h + p, h);
    store(b.hr + p, hr);
    store(b.log_term + p, hr * SLURRY_LANES(xi_per_gap));
    vd vsx = gather(s.pvx, jp);
    vsx += load(b.zs + p) * s.le_velocity;  // the velocity of the Lees-Edwards image of s
    store(b.vx + p, gather(s.pvx, ip) - vsx);
    store(b.vy + p, gather(s.pvy, ip) - gather(s.pvy, jp));
    store(b.vz + p, gather(s.pvz, ip) - gather(s.pvz, jp));
  }
  // Stage 3: L = ln(1/xi) (lubrication_pair's log_term) for the lubricated lanes, +0.0 in the
  // others (their xi, which may be 0 for a species pair without lubrication, becomes 1 first, so
  // that log_lanes stays on its fast path).
  for (int p = 0; p < n_lanes; p += kW) {
    const KindLanes kl = kind_lanes(b.kind + p);
    const vi lubricated = load(b.h + p) < SLURRY_LANES(lub_cut);
    if (!lanes(lubricated)) continue;  // stage 4a does not read it
    const vd xi = load(b.log_term + p);
    store(b.log_term + p, keep(-fast_math::log_lanes(lubricated ? xi : vd{} + 1.0), lubricated));
  }
  // Stage 4a: lubrication, Eqs. (15)-(16), as lubrication_pair<true> (see there for the
  // expansion): the pair's force and torques start as these (+0.0 in a lane without).
  for (int p = 0; p < n_lanes; p += kW) {
    const KindLanes kl = kind_lanes(b.kind + p);
    const vi lubricated = load(b.h + p) < SLURRY_LANES(lub_cut);
    if (!lanes(lubricated)) {
      const vd zero{};
      for (double* a : {b.f_x, b.f_y, b.f_z, b.tr_x, b.tr_y, b.tr_z, b.ts_x, b.ts_y, b.ts_z}) store(a + p, zero);
      continue;
    }
    const std::uint32_t* ip = b.i + p;
    const std::uint32_t* jp = b.j + p;
    const vd kx = load(b.kx + p), ky = load(b.ky + p), kz = load(b.kz + p);
    const vd L = load(b.log_term + p);
    // du = u_r - u_s and the rotations relative to the undisturbed flow (pair_pass, frame).
    vd dux = load(b.vx + p), duy = load(b.vy + p), duz = load(b.vz + p);
    vd rx = gather(s.pwx, ip), ry = gather(s.pwy, ip), rz = gather(s.pwz, ip);
    vd sx = gather(s.pwx, jp), sy = gather(s.pwy, jp), sz = gather(s.pwz, jp);
    if (s.flow_u) {
      dux -= gather_member(s.flow_u, ip, &Vec3::x) - gather_member(s.flow_u, jp, &Vec3::x);
      duy -= gather_member(s.flow_u, ip, &Vec3::y) - gather_member(s.flow_u, jp, &Vec3::y);
      duz -= gather_member(s.flow_u, ip, &Vec3::z) - gather_member(s.flow_u, jp, &Vec3::z);
      rx -= gather_member(s.flow_w, ip, &Vec3::x);
      ry -= gather_member(s.flow_w, ip, &Vec3::y);
      rz -= gather_member(s.flow_w, ip, &Vec3::z);
      sx -= gather_member(s.flow_w, jp, &Vec3::x);
      sy -= gather_member(s.flow_w, jp, &Vec3::y);
      sz -= gather_member(s.flow_w, jp, &Vec3::z);
    } else {
      dux += s.lub_shear * load(b.dz + p);
      rx -= 0.0; ry -= s.omega_flow_y; rz -= 0.0;  // omega - omega_flow, as the one loop
      sx -= 0.0; sy -= s.omega_flow_y; sz -= 0.0;
    }
    {  // F_r = (YA - XA) du_n k - YA du + (B11 omega_r + B21 omega_s) x k
      const vd XA = SLURRY_LANES(normal_inv_h) / load(b.hr + p) + SLURRY_LANES(normal_log) * L;
      const vd YA = SLURRY_LANES(tangential) * L;
      const vd B11 = SLURRY_LANES(coupling_rr) * L, B21 = SLURRY_LANES(coupling_rs) * L;
      const vd spx = B11 * rx + B21 * sx, spy = B11 * ry + B21 * sy, spz = B11 * rz + B21 * sz;
      const vd tn = (YA - XA) * (dux * kx + duy * ky + duz * kz);
      store(b.f_x + p, keep(tn * kx - YA * dux + (spy * kz - spz * ky), lubricated));
      store(b.f_y + p, keep(tn * ky - YA * duy + (spz * kx - spx * kz), lubricated));
      store(b.f_z + p, keep(tn * kz - YA * duz + (spx * ky - spy * kx), lubricated));
    }
    const vd wr_n = rx * kx + ry * ky + rz * kz;
    const vd ws_n = sx * kx + sy * ky + sz * kz;
    const vd dkx = duy * kz - duz * ky, dky = duz * kx - dux * kz, dkz = dux * ky - duy * kx;  // du x k
    const vd C12 = SLURRY_LANES(rotation_rs) * L;
    {  // T_r = (C11 omega_r.k + C12 omega_s.k) k - B11 du x k - (C11 omega_r + C12 omega_s)
      const vd B11 = SLURRY_LANES(coupling_rr) * L, C11 = SLURRY_LANES(rotation_rr) * L;
      const vd t = C11 * wr_n + C12 * ws_n;
      store(b.tr_x + p, keep(t * kx - B11 * dkx - (C11 * rx + C12 * sx), lubricated));
      store(b.tr_y + p, keep(t * ky - B11 * dky - (C11 * ry + C12 * sy), lubricated));
      store(b.tr_z + p, keep(t * kz - B11 * dkz - (C11 * rz + C12 * sz), lubricated));
    }
    {  // T_s = (C22 omega_s.k + C12 omega_r.k) k - B21 du x k - (C22 omega_s + C12 omega_r)
      const vd B21 = SLURRY_LANES(coupling_rs) * L, C22 = SLURRY_LANES(rotation_ss) * L;
      const vd t = C22 * ws_n + C12 * wr_n;
      store(b.ts_x + p, keep(t * kx - B21 * dkx - (C22 * sx + C12 * rx), lubricated));
      store(b.ts_y + p, keep(t * ky - B21 * dky - (C22 * sy + C12 * ry), lubricated));
      store(b.ts_z + p, keep(t * kz - B21 * dkz - (C22 * sz + C12 * rz), lubricated));
    }
  }
  // Stage 4b: contact and repulsion. The one loop sums f = ((0 + F_contact) + F_repulsion) +
  // F_lubrication and T = (0 + T_contact) + T_lubrication; here F_lubrication is already in f_*,
  // and base = (0 + F_contact) + F_repulsion is added to it last (x + y = y + x exactly).
  for (int p = 0; p < n_lanes; p += kW) {
    const KindLanes kl = kind_lanes(b.kind + p);
    const vd h = load(b.h + p);
    const int touching = lanes(h < SLURRY_LANES(contact_gap));
    const vi repels = h < SLURRY_LANES(rep_cut);
    const int live = n - p >= kW ? kAllLanes : (1 << (n - p)) - 1;  // pad lanes are not pairs
    for (int m = live & ~touching; m; m &= m - 1) release_history(s.hist, b.q[p + __builtin_ctz(m)]);
    if (!touching && !lanes(repels)) continue;  // f = 0 + F_lubrication: already there
    vd bx{}, by{}, bz{};
    if (touching) {
      // Contact, Eqs. (26)-(31) (contact_lanes); T = (0 + T_contact) + T_lubrication straight
      // away; the touching pairs' springs back into the history.
      const ContactLanes c = contact_lanes(b, s, p, kl);
      const vi on = h < SLURRY_LANES(contact_gap);
      bx = keep(0.0 + c.fx, on);
      by = keep(0.0 + c.fy, on);
      bz = keep(0.0 + c.fz, on);
      const auto add_torque = [&](double* t, vd v) { store(t + p, on ? (0.0 + v) + load(t + p) : load(t + p)); };
      add_torque(b.tr_x, c.trx);
      add_torque(b.tr_y, c.tr_y);
      add_torque(b.tr_z, c.trz);
      add_torque(b.ts_x, c.tsx);
      add_torque(b.ts_y, c.tsy);
      add_torque(b.ts_z, c.tsz);
      for (int m = live & touching; m; m &= m - 1) {
        const int l = __builtin_ctz(m);
        const std::uint32_t q = b.q[p + l];
        s.hist.sx[q] = c.sx[l];
        s.hist.sy[q] = c.sy[l];
        s.hist.sz[q] = c.sz[l];
        s.hist.touching[q] = 1;
      }
    }
    if (lanes(repels)) {
      // Repulsion, Eq. (35) (repulsive_force): F0 up to the asperity contact, then F0 exp(-(h -
      // delta)/lambda_D); the force on r is -|F| k.
      const vd delta = SLURRY_LANES(rep_delta), F0 = SLURRY_LANES(rep_F0);
      const vd x = keep((delta - h) * SLURRY_LANES(rep_inv_debye), repels);  // 0 in a lane without
      const vd rf = h <= delta ? F0 : F0 * fast_math::exp_lanes(x);
      const vd m = -rf;
      bx += keep(m * load(b.kx + p), repels);
      by += keep(m * load(b.ky + p), repels);
      bz += keep(m * load(b.kz + p), repels);
    }
    store(b.f_x + p, bx + load(b.f_x + p));
    store(b.f_y + p, by + load(b.f_y + p));
    store(b.f_z + p, bz + load(b.f_z + p));
  }
#undef SLURRY_LANES
}
