#!/usr/bin/env python3
"""The repulsive-particle figures of the paper from a `slurry analyze` report (docs/analysis.md).

  Fig. 6a: histogram of the surface gaps h/H of the repulsive pairs (separations.csv of the run
           whose gamma-dot/gamma-dot* is nearest --fig6a-x, default 0.4 as in the paper), with
           the force-weighted mean h-bar/H of Eq. (61);
  Fig. 6b: h-bar and H of Eq. (55) over the Debye length against gamma-dot/gamma-dot*;
  Fig. 7:  (a) phi_j (regime-wise, Sec. VI.B.3) and phi_j* (Eq. 56 with H = h-bar) and
           (b) lambda of Eq. (57) against gamma-dot/gamma-dot*, for the sweep with the longest
           Debye length (Figs. 6a, 7; the paper's 0.05 a);
  Fig. 9:  phi_j* and lambda for every rate sweep (one per Debye length).

Usage:
  tools/plot_repulsion.py REPORT.json [--out PREFIX] [--fig6a-x X]

REPORT.json is `slurry analyze DIR... --out REPORT.json`; the run folders it names must still be
there for Fig. 6a. Writes PREFIX_fig6a, PREFIX_fig6b, PREFIX_fig7, PREFIX_fig9 as PNG and SVG
(PREFIX defaults to "repulsion"). Needs Python 3 and matplotlib (Debian: python3-matplotlib, run with
/usr/bin/python3).
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    sys.exit("plot_repulsion.py: matplotlib is missing: apt-get install python3-matplotlib "
             "(and run it with Debian's /usr/bin/python3)")


def save(fig, prefix, suffix):
    for ext in ("png", "svg"):
        path = f"{prefix}_{suffix}.{ext}"
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        fig.savefig(path, dpi=150, bbox_inches="tight")
        print(path)
    plt.close(fig)


def sweeps(rep):
    """Rate sweeps as lists of run rows (sorted by rate ratio), labelled by the Debye length."""
    runs = rep["runs"]
    out = []
    for s in rep.get("rate_sweeps", []):
        rows = [runs[i] for i in s["runs"]]  # indices into the report's runs, as slurry analyze writes them
        rows = [r for r in rows if r.get("rate_ratio") is not None]
        rows.sort(key=lambda r: r["rate_ratio"])
        if rows:
            a = rows[0]["a"]
            out.append((f"$\\kappa^{{-1}}$ = {rows[0]['debye_length'] / a:.3g} a, $\\phi$ = {rows[0]['phi']:.3g}", rows))
    # the longest Debye length first: the paper's reference sweep (Figs. 5-7 use 0.05 a)
    out.sort(key=lambda s: -s[1][0]["debye_length"])
    return out


def regimes(ax, rep):
    st = rep.get("settings", {})
    for x in (st.get("frictionless_below", 0.3), st.get("frictional_above", 10)):
        if x:
            ax.axvline(x, color="0.6", ls=":", lw=1)


def fig6a(rep, prefix, x_target):
    best = None
    for label, rows in sweeps(rep)[:1]:
        for r in rows:
            if r.get("H") and os.path.exists(os.path.join(r["dir"], "separations.csv")):
                d = abs(math.log(r["rate_ratio"] / x_target))
                if best is None or d < best[0]:
                    best = (d, r, label)
    if best is None:
        print("plot_repulsion.py: no run with separations.csv for Fig. 6a", file=sys.stderr)
        return
    _, r, label = best
    h, n = [], []
    with open(os.path.join(r["dir"], "separations.csv")) as f:
        for row in csv.DictReader(f):
            h.append(float(row["h"]))
            n.append(float(row["pairs_per_sample"]))
    H = r["H_eq55"] if r.get("H_eq55") and r["H_eq55"] > 0 else r["H"]
    dh = (h[1] - h[0]) if len(h) > 1 else 1.0
    total = sum(n) * dh / H or 1.0
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.bar([x / H for x in h], [v / total for v in n], width=dh / H, color="tab:blue", alpha=0.7,
           label="pairs (normalised)")
    if r.get("h_bar"):
        ax.axvline(r["h_bar"] / H, color="tab:red", label=f"$\\bar h/H$ = {r['h_bar'] / H:.2f} (Eq. 61)")
    ax.axvline(1.0, color="k", ls="--", lw=1, label="$h/H$ = 1 (Eq. 55)")
    ax.set_xlabel("$h/H$")
    ax.set_ylabel("$g(h)$ (normalised)")
    ax.set_title(f"{label}, $\\dot\\gamma/\\dot\\gamma^*$ = {r['rate_ratio']:.3g}", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, prefix, "fig6a")


def fig6b(rep, prefix):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for k, (label, rows) in enumerate(sweeps(rep)):
        lam = rows[0]["debye_length"]
        xs = [r["rate_ratio"] for r in rows if r.get("h_bar")]
        ax.plot(xs, [r["h_bar"] / lam for r in rows if r.get("h_bar")], "o", color=f"C{k}",
                label=f"$\\bar h/\\kappa^{{-1}}$, {label}")
        xm = [r["rate_ratio"] for r in rows if r.get("H_eq55") and r["rate_ratio"] < 1]
        ax.plot(xm, [r["H_eq55"] / lam for r in rows if r.get("H_eq55") and r["rate_ratio"] < 1], "-", color=f"C{k}",
                label=f"$H/\\kappa^{{-1}}$ (Eq. 55), {label}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("$\\dot\\gamma/\\dot\\gamma^*$")
    ax.set_ylabel("distance / Debye length")
    regimes(ax, rep)
    ax.legend(fontsize=7)
    save(fig, prefix, "fig6b")


def jamming_and_lambda(rep, prefix, which, suffix):
    sw = sweeps(rep)[:which]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 3.6))
    fig.subplots_adjust(wspace=0.32)
    for k, (label, rows) in enumerate(sw):
        x = [r["rate_ratio"] for r in rows]
        if k == 0 or which > 1:
            a1.plot(x, [r["phi_j_star"] for r in rows], "o-", color=f"C{k}", label=f"$\\phi_j^*$ (Eq. 56), {label}")
        if k == 0:
            a1.plot(x, [r["phi_j"] for r in rows], "s--", color="0.4", mfc="none", label="$\\phi_j$ (regime-wise)")
        xl = [r["rate_ratio"] for r in rows if r.get("lambda") is not None]
        a2.errorbar(xl, [r["lambda"] for r in rows if r.get("lambda") is not None],
                    yerr=[r.get("lambda_err") or 0 for r in rows if r.get("lambda") is not None], fmt="o-",
                    color=f"C{k}", capsize=2, label=label)
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.set_xlabel("$\\dot\\gamma/\\dot\\gamma^*$")
        regimes(ax, rep)
        ax.legend(fontsize=7)
    a1.set_ylabel("jamming volume fraction")
    a2.set_ylabel("$\\lambda$ (Eq. 57, C = 1)")
    save(fig, prefix, suffix)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("report")
    p.add_argument("--out", default="repulsion")
    p.add_argument("--fig6a-x", type=float, default=0.4)
    a = p.parse_args()
    with open(a.report) as f:
        rep = json.load(f)
    if not sweeps(rep):
        sys.exit("plot_repulsion.py: the report has no rate sweep of repulsive runs")
    fig6a(rep, a.out, a.fig6a_x)
    fig6b(rep, a.out)
    jamming_and_lambda(rep, a.out, 1, "fig7")
    jamming_and_lambda(rep, a.out, 99, "fig9")


if __name__ == "__main__":
    main()
