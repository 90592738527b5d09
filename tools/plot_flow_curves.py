#!/usr/bin/env python3
"""Flow curves from `slurry analyze`, as in the paper's figures (docs/analysis.md).

  Fig. 4 style: eta_r against phi for each phi sweep, with its Krieger-Dougherty fit (Eq. 51)
                and phi_j marked;
  Fig. 5 style: eta_r and its contributions (fluid/BG, lubrication, contact, repulsion) against
                gamma-dot/gamma-dot* (log-log) for each rate sweep, with the modified KD law
                (Eq. 57, per-run lambda and phi_j*), the non-repulsive levels and the regimes;
  Fig. 8 style: eta_r of all rate sweeps together (e.g. several Debye lengths), when there are
                several.

Usage:
  tools/plot_flow_curves.py REPORT.json [--out PREFIX]        # a `slurry analyze --out` report
  tools/plot_flow_curves.py DIR... [--slurry CMD] [--out PREFIX]  # runs: calls `slurry analyze --json`

Writes PREFIX_phi.{png,svg}, PREFIX_rate_<group>_phi<phi>.{png,svg}, PREFIX_rate_all.{png,svg}
(PREFIX defaults to "flow_curves"). Needs Python 3 and matplotlib (Debian: apt-get install
python3-matplotlib; that is /usr/bin/python3's matplotlib).
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    sys.exit("plot_flow_curves.py: matplotlib is missing: apt-get install python3-matplotlib "
             "(and run it with Debian's /usr/bin/python3)")

CONTRIBUTIONS = [("contact", "contact", "tab:blue", "v"), ("repulsion", "repulsion", "tab:green", "^"),
                 ("lubrication", "lubrication", "tab:purple", "D"), ("fluid", "fluid (BG)", "tab:gray", "o")]


def load_report(args):
    if len(args.inputs) == 1 and os.path.isfile(args.inputs[0]):
        with open(args.inputs[0]) as f:
            return json.load(f)
    cmd = shlex.split(args.slurry) + ["analyze", "--json"] + args.inputs
    if args.fix_C is not None:
        cmd += ["--fix-C", str(args.fix_C)]
    if args.fix_lambda is not None:
        cmd += ["--fix-lambda", str(args.fix_lambda)]
    try:
        out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        sys.exit(f"plot_flow_curves.py: `{' '.join(cmd)}` failed: {e}")
    return json.loads(out)


def default_slurry():
    if os.path.exists("./run"):
        return "./run slurry"
    return "slurry"


def kd(phi, C, lam, phi_j):
    return C * (1.0 - phi / phi_j) ** (-lam)


def save(fig, prefix, suffix):
    paths = []
    for ext in ("png", "svg"):
        path = f"{prefix}_{suffix}.{ext}"
        d = os.path.dirname(path)
        if d:
            os.makedirs(d, exist_ok=True)
        fig.savefig(path, dpi=150, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    print("wrote " + ", ".join(paths))


def group_label(rep, gid):
    for g in rep["groups"]:
        if g["id"] == gid:
            return g["label"]
    return gid


def plot_phi(rep, prefix):
    fits = [f for f in rep["kd_fits"]]
    if not fits:
        return
    fig, ax = plt.subplots(figsize=(6, 4.5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, f in enumerate(fits):
        c = colors[k % len(colors)]
        pts = sorted(f["points"], key=lambda p: p["phi"])
        label = f"{f['group']}: {group_label(rep, f['group'])}"
        if f.get("rate_ratio") is not None:
            label += f", x = {f['rate_ratio']:.3g}"
        ax.errorbar([p["phi"] for p in pts], [p["eta_r"] for p in pts],
                    yerr=[p["eta_r_err"] or 0 for p in pts], fmt="o", color=c, ms=5, capsize=2, label=label)
        if f.get("error"):
            continue
        C, lam, pj = f["C"]["value"], f["lambda"]["value"], f["phi_j"]["value"]
        lo = min(p["phi"] for p in pts)
        lo = max(0.0, lo - 0.05)
        hi = pj - 0.002 * pj
        n = 200
        xs = [lo + (hi - lo) * i / (n - 1) for i in range(n)]
        lo_ci, hi_ci = f["phi_j"]["ci95"]
        ci = "" if f["phi_j"]["fixed"] or lo_ci is None else f" [{lo_ci:.3f}, {hi_ci:.3f}]"
        ax.plot(xs, [kd(x, C, lam, pj) for x in xs], "-", color=c, lw=1.2,
                label=f"Eq. (51): $\\phi_j$ = {pj:.3f}{ci}, C = {C:.3g}, $\\lambda$ = {lam:.3g}")
        ax.axvline(pj, color=c, ls="--", lw=0.8)
    ax.set_yscale("log")
    etas = [p["eta_r"] for f in fits for p in f["points"] if p["eta_r"] > 0]
    if etas:
        ax.set_ylim(min(etas) / 2, max(etas) * 20)  # the fitted curves diverge at phi_j
    ax.set_xlabel(r"$\phi$")
    ax.set_ylabel(r"$\eta_r$")
    ax.set_title("Relative viscosity against volume fraction (cf. Fig. 4)", fontsize=10)
    ax.legend(fontsize=6.5, loc="upper left")
    save(fig, prefix, "phi")


def nonrepulsive_levels(rep, sweep_group, phi):
    """eta_r of the non-repulsive KD fits of the same particles at this phi (Fig. 5's dotted lines)."""
    g0 = next(g for g in rep["groups"] if g["id"] == sweep_group)
    out = []
    for f in rep["kd_fits"]:
        g = next(g for g in rep["groups"] if g["id"] == f["group"])
        if g["repulsion"] or f.get("error") or g["radii"] != g0["radii"] or g["boundary"] != g0["boundary"]:
            continue
        if phi >= f["phi_j"]["value"]:
            continue
        eta = kd(phi, f["C"]["value"], f["lambda"]["value"], f["phi_j"]["value"])
        out.append((g["friction"], eta))
    return out


def plot_rate(rep, prefix):
    sweeps = rep.get("rate_sweeps", [])
    runs = rep["runs"]
    s = rep.get("settings", {})
    for sw in sweeps:
        rs = [runs[i] for i in sw["runs"]]
        x = [r["rate_ratio"] for r in rs]
        fig, ax = plt.subplots(figsize=(6, 4.5))
        ax.errorbar(x, [r["eta_r"] for r in rs], yerr=[r["eta_r_err"] or 0 for r in rs], fmt="s", color="tab:red",
                    ms=6, capsize=2, label=r"$\eta_r$")
        skipped = []
        for key, label, color, marker in CONTRIBUTIONS:
            xs, ys = [], []
            for r, xi in zip(rs, x):
                v = (r.get("contributions") or {}).get(key)
                if v is None:
                    continue
                if v > 0:
                    xs.append(xi)
                    ys.append(v)
                elif v < 0:
                    skipped.append(key)
            if xs:
                ax.plot(xs, ys, marker=marker, ls=":", color=color, ms=4, lw=0.8, label=label)
        # modified KD law, Eq. (57): C (1 - phi/phi_j*)^-lambda with each run's lambda and phi_j*
        mk = [(xi, kd(r["phi"], s.get("fix_C") or 1.0, r["lambda"], r["phi_j_star"])) for r, xi in zip(rs, x)
              if r.get("lambda") is not None and r.get("phi_j_star") is not None]
        if mk:
            ax.plot([m[0] for m in mk], [m[1] for m in mk], "-", color="k", lw=1.0, label="Eq. (57)")
        for mu, eta in nonrepulsive_levels(rep, sw["group"], sw["phi"]):
            ax.axhline(eta, ls="-.", lw=0.8, color="tab:blue" if mu > 0 else "tab:orange",
                       label=f"no repulsion, $\\mu$ = {mu:g} (Eq. 51 fit)")
        for b in (s.get("frictionless_below"), s.get("frictional_above")):
            if b:
                ax.axvline(b, color="0.6", ls=":", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\dot\gamma/\dot\gamma^\star$")
        ax.set_ylabel(r"$\eta_r$ and contributions")
        lam_d = rs[0].get("debye_length")
        title = f"{sw['group']}: $\\phi$ = {sw['phi']:.3g}"
        if lam_d and rs[0].get("a"):
            title += f", $\\kappa^{{-1}}$ = {lam_d / rs[0]['a']:.3g} a"
        title += f" (cf. Fig. 5)\n{group_label(rep, sw['group'])}"
        ax.set_title(title, fontsize=9)
        if skipped:
            ax.text(0.01, 0.01, "not shown (negative): " + ", ".join(sorted(set(skipped))), fontsize=6,
                    transform=ax.transAxes)
        ax.legend(fontsize=7)
        save(fig, prefix, f"rate_{sw['group']}_phi{sw['phi']:.3g}")
    if len(sweeps) > 1:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for sw in sweeps:
            rs = [runs[i] for i in sw["runs"]]
            lab = f"{sw['group']}, $\\phi$ = {sw['phi']:.3g}"
            if rs[0].get("debye_length") and rs[0].get("a"):
                lab += f", $\\kappa^{{-1}}$ = {rs[0]['debye_length'] / rs[0]['a']:.3g} a"
            ax.errorbar([r["rate_ratio"] for r in rs], [r["eta_r"] for r in rs],
                        yerr=[r["eta_r_err"] or 0 for r in rs], fmt="o-", ms=4, capsize=2, lw=0.8, label=lab)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\dot\gamma/\dot\gamma^\star$")
        ax.set_ylabel(r"$\eta_r$")
        ax.set_title("Relative viscosity of the rate sweeps (cf. Fig. 8)", fontsize=10)
        ax.legend(fontsize=7)
        save(fig, prefix, "rate_all")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", help="an analyze JSON report, or run folders")
    p.add_argument("--out", default="flow_curves", help="output prefix (default: flow_curves)")
    p.add_argument("--slurry", default=None, help="command that runs slurry (default: ./run slurry, or slurry)")
    p.add_argument("--fix-C", type=float, default=None, help="passed to slurry analyze (run folders only)")
    p.add_argument("--fix-lambda", type=float, default=None, help="passed to slurry analyze (run folders only)")
    args = p.parse_args()
    if args.slurry is None:
        args.slurry = default_slurry()
    rep = load_report(args)
    if rep.get("schema", "").split("/")[0] != "slurry-analyze":
        sys.exit("plot_flow_curves.py: not a `slurry analyze` report (schema missing)")
    plot_phi(rep, args.out)
    plot_rate(rep, args.out)
    if not rep["kd_fits"] and not rep.get("rate_sweeps"):
        print("nothing to plot: no phi sweep (>= 2 volume fractions) and no repulsive rate sweep")


if __name__ == "__main__":
    main()
