#!/usr/bin/env python3
"""The paper's Fig. 2 from a tools/fig2.sh campaign: instantaneous layer profiles of the fluid and
solid x-velocity (over the top wall's velocity) and of the fluid shear rate (over the nominal
rate) against z/Lz, at phi = 0.48 and 0.58, with the time averages over the window dashed.

    /usr/bin/python3 tools/plot_fig2.py [OUT] [PREFIX]     (defaults: out/fig2, docs/img/fig2)

writes PREFIX.png and PREFIX.svg. Needs Debian's python3-matplotlib."""
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_common import read_csv, save_png_svg  # noqa: E402



def header_numbers(path):
    with open(path) as f:
        first = f.readline()
    gd = float(re.search(r"nominal shear rate ([0-9.eE+-]+)", first).group(1))
    u = float(re.search(r"top wall velocity ([0-9.eE+-]+)", first).group(1))
    return gd, u


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/fig2"
    prefix = sys.argv[2] if len(sys.argv) > 2 else "docs/img/fig2"
    phis = ["0.48", "0.58"]
    fig, axes = plt.subplots(2, 2, figsize=(9, 8), sharey=True)
    for col, phi in enumerate(phis):
        d = os.path.join(out, "phi" + phi)
        snaps = sorted(glob.glob(os.path.join(d, "profiles_strain_*.csv")),
                       key=lambda p: float(re.search(r"strain_([0-9.]+)\.csv", p).group(1)))
        if not snaps:
            print(f"no snapshots in {d}", file=sys.stderr)
            continue
        gd, U = header_numbers(snaps[0])
        Lz = U / gd
        av, au = axes[0][col], axes[1][col]
        for k, s in enumerate(snaps):
            strain = re.search(r"strain_([0-9.]+)\.csv", s).group(1)
            p = read_csv(s)
            z = [v / Lz for v in p["z"]]
            c = f"C{k}"
            av.plot([v / U for v in p["u_x_fluid"]], z, "-", color=c, label=f"fluid, strain {strain}")
            av.plot([v / U for v in p["u_x_solid"]], z, "o", color=c, ms=4, mfc="none", label=f"solid, strain {strain}")
            au.plot([v / gd for v in p["shear_rate_fluid"]], z, "-o", color=c, ms=3, label=f"strain {strain}")
        prof = os.path.join(d, "profiles.csv")
        if os.path.exists(prof):
            p = read_csv(prof)
            z = [v / Lz for v in p["z"]]
            av.plot([v / U for v in p["u_x_fluid"]], z, "k--", lw=1.5, label="fluid, time average")
            if "shear_rate_fluid" in p:
                au.plot([v / gd for v in p["shear_rate_fluid"]], z, "k--", lw=1.5, label="time average")
        av.plot([0, 1], [0, 1], ":", color="grey", lw=1, label="ideal simple shear")
        au.axvline(1.0, ls=":", color="grey", lw=1)
        av.set_title(f"phi = {phi}: velocity")
        au.set_title(f"phi = {phi}: fluid shear rate")
        av.set_xlabel("<u>_x / U_wall")
        au.set_xlabel("gamma-dot_e / gamma-dot (nominal)")
        av.legend(fontsize=6)
        au.legend(fontsize=6)
    for row in axes:
        row[0].set_ylabel("z / Lz")
    fig.tight_layout()
    save_png_svg(fig, prefix, 110)
    print(f"wrote {prefix}.png and {prefix}.svg")


if __name__ == "__main__":
    main()
