#!/usr/bin/env python3
"""The paper's Fig. 3 from `slurry validate porous_medium`: the fluid x-velocity (over the moving
wall's) in a shear flow through a motionless bed, near the moving wall, at phi = 0.55 (a) and
0.10 (b). Eq. (59) (the Brinkman profile U sinh(z/xi)/sinh(Lz/xi), xi of Eq. (60) with Di Felice's
low-Re drag) as a line; the uniform bed solved on the paper's 10 um cells (crosses) and on a fine
grid (dots); the real frozen bed of 5/7 um spheres on 10 um cells (squares), its void fraction by
the divided approach. The x axis is the distance from the moving wall (the uniform beds are 1 mm
tall, the frozen beds 100 and 150 um), not the paper's z/Lz, so that all beds share one axis.

    ./run slurry validate porous_medium --out OUT
    /usr/bin/python3 tools/plot_fig3.py [OUT] [PREFIX]   (defaults: out/validate, docs/img/fig3)

writes PREFIX.png and PREFIX.svg. Needs Debian's python3-matplotlib."""
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_common import read_csv, save_png_svg  # noqa: E402



def height(z):
    """Lz from the cell centres of a uniform column: the last centre plus half a cell."""
    return z[-1] + 0.5 * (z[1] - z[0])


def case_numbers(case_toml):
    """xi (m) and U_wall (m/s) that `slurry validate` wrote into the variant's case.toml."""
    with open(case_toml) as f:
        text = f.read()
    xi = float(re.search(r"xi = ([0-9.eE+-]+) m", text).group(1))
    u = float(re.search(r"wall_velocity = ([0-9.eE+-]+)", text).group(1))
    return xi, u


def finest(study_dir):
    """The finest refinement of a uniform-bed study (sub-folders h<size>um)."""
    subs = [d for d in os.listdir(study_dir) if re.fullmatch(r"h[0-9.]+um", d)]
    return os.path.join(study_dir, min(subs, key=lambda d: float(d[1:-2])))


def panel(ax, root, phi, reach_um):
    study = os.path.join(root, "porous_medium", f"phi{phi}")
    xi, u_wall = case_numbers(os.path.join(study, "case.toml"))
    coarse = read_csv(os.path.join(study, "profile.csv"))
    fine = read_csv(os.path.join(finest(study), "profile.csv"))
    lz = height(coarse["z"])
    n = 400
    d = [reach_um * 1e-6 * i / n for i in range(n + 1)]
    exact = [math.sinh((lz - s) / xi) / math.sinh(lz / xi) for s in d]
    ax.plot([s * 1e6 for s in d], exact, "-", color="tab:blue", label="Eq. (59), uniform bed")

    def near(profile, lz_own, u):
        pts = [((lz_own - z) * 1e6, v / u) for z, v in zip(profile["z"], profile["u_x"]) if lz_own - z <= reach_um * 1e-6]
        return [p[0] for p in pts], [p[1] for p in pts]

    h_fine = (fine["z"][1] - fine["z"][0]) * 1e6
    x, y = near(fine, height(fine["z"]), u_wall)
    ax.plot(x, y, ".", color="tab:green", ms=3, label=f"uniform bed, {h_fine:g} um cells")
    x, y = near(coarse, lz, u_wall)
    ax.plot(x, y, "x", color="tab:red", ms=8, mew=2, label="uniform bed, 10 um cells (paper's grid)")
    bed_file = os.path.join(root, "porous_medium", f"bed_phi{phi}", "profile.csv")
    if os.path.exists(bed_file):
        bed = read_csv(bed_file)
        lz_bed = height(bed["z"])
        with open(os.path.join(os.path.dirname(bed_file), "case.toml")) as f:
            u_bed = float(re.search(r"U_wall = ([0-9.eE+-]+) m/s", f.read()).group(1))
        x, y = near(bed, lz_bed, u_bed)
        ax.plot(x, y, "s", mfc="none", color="k", ms=7, label="frozen 5/7 um spheres, 10 um cells")
    ax.set_xlabel("distance from the moving wall (um)")
    ax.set_ylabel(r"$\langle u\rangle_{e,x} / U_{wall}$")
    ax.set_title(f"phi = {phi}  (xi = {xi * 1e6:.2f} um)")
    ax.set_xlim(0, reach_um)
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "out/validate"
    prefix = sys.argv[2] if len(sys.argv) > 2 else "docs/img/fig3"
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    panel(axes[0], root, "0.55", 30.0)
    panel(axes[1], root, "0.10", 80.0)
    axes[0].text(0.02, 0.04, "(a)", transform=axes[0].transAxes)
    axes[1].text(0.02, 0.04, "(b)", transform=axes[1].transAxes)
    fig.tight_layout()
    save_png_svg(fig, prefix, 130)
    print(f"{prefix}.png, {prefix}.svg")


if __name__ == "__main__":
    main()
