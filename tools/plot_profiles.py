#!/usr/bin/env python3
"""z-profiles of a run (profiles.csv, README "Outputs"), as in the paper's Fig. 2 and its
supplementary Sec. V: height z against the fluid and solid x-velocity, the solid shear rate, the
volume fraction phi and the local relative viscosity eta_r_local (each panel only when its
columns are in the file).

Usage:
  tools/plot_profiles.py RUN_DIR_or_profiles.csv... [--out PREFIX] [--normalise]

Several inputs are overlaid. --normalise plots z/Lz and u/U_wall, Lz and U_wall read from the
run's case.toml (domain.size, domain.wall_velocity or domain.shear_rate); otherwise SI units
(z in um). Writes PREFIX.png and PREFIX.svg (default PREFIX: "profiles"). Needs Python 3 and
matplotlib (Debian: apt-get install python3-matplotlib, for /usr/bin/python3).
"""
import argparse
import csv
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    sys.exit("plot_profiles.py: matplotlib is missing: apt-get install python3-matplotlib "
             "(and run it with Debian's /usr/bin/python3)")

try:
    import tomllib  # Python >= 3.11
except ImportError:  # pragma: no cover
    tomllib = None


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_profiles.py: {path}: no rows")
    if "z" not in rows[0]:
        sys.exit(f"plot_profiles.py: {path}: no 'z' column (is it a slurry profiles.csv?)")
    cols = {}
    for k in rows[0]:
        try:
            cols[k] = [float(r[k]) for r in rows]
        except (TypeError, ValueError):
            pass
    return cols


def case_scales(run_dir):
    """(Lz, U_wall) from case.toml, or None."""
    path = os.path.join(run_dir, "case.toml")
    if tomllib is None or not os.path.isfile(path):
        return None
    with open(path, "rb") as f:
        c = tomllib.load(f)
    d = c.get("domain", {})
    size = d.get("size")
    if not isinstance(size, list) or len(size) != 3 or not all(isinstance(v, (int, float)) for v in size):
        return None
    Lz = float(size[2])
    if isinstance(d.get("wall_velocity"), (int, float)) and d["wall_velocity"] > 0:
        U = float(d["wall_velocity"])
    elif isinstance(d.get("shear_rate"), (int, float)) and d["shear_rate"] > 0:
        U = float(d["shear_rate"]) * Lz
    else:
        return None
    return Lz, U


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", help="run folders (with profiles.csv) or profiles.csv files")
    p.add_argument("--out", default="profiles", help="output prefix (default: profiles)")
    p.add_argument("--normalise", action="store_true", help="z/Lz and u/U_wall (needs case.toml)")
    args = p.parse_args()

    data = []
    for inp in args.inputs:
        path = os.path.join(inp, "profiles.csv") if os.path.isdir(inp) else inp
        if not os.path.isfile(path):
            sys.exit(f"plot_profiles.py: {path}: not found")
        run_dir = os.path.dirname(os.path.abspath(path))
        scales = case_scales(run_dir)
        if args.normalise and scales is None:
            sys.exit(f"plot_profiles.py: --normalise needs {os.path.join(run_dir, 'case.toml')} with domain.size "
                     "and domain.wall_velocity or domain.shear_rate")
        label = os.path.basename(run_dir) if len(args.inputs) > 1 else os.path.basename(run_dir)
        data.append((label, read_csv(path), scales))

    panels = [("velocity", ["u_x_fluid", "u_x_solid"]), ("shear_rate", ["shear_rate_solid"]), ("phi", ["phi"]),
              ("eta", ["eta_r_local"])]
    panels = [(n, cs) for n, cs in panels if any(c in d[1] for d in data for c in cs)]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.0 * len(panels), 4.5), sharey=True, squeeze=False)
    axes = axes[0]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, cols, scales) in enumerate(data):
        c = colors[k % len(colors)]
        if args.normalise:
            Lz, U = scales
            z = [v / Lz for v in cols["z"]]
        else:
            Lz, U = 1.0, 1.0
            z = [v * 1e6 for v in cols["z"]]
        for ax, (name, cs) in zip(axes, panels):
            for col in cs:
                if col not in cols:
                    continue
                v = cols[col]
                if name == "velocity":
                    v = [x / U for x in v]
                    style = "-" if col == "u_x_fluid" else "o"
                    lab = f"{label}: {'fluid' if col == 'u_x_fluid' else 'solid'}"
                    ax.plot(v, z, style, color=c, ms=3, lw=1.0, label=lab, mfc="none" if style == "o" else None)
                elif name == "shear_rate":
                    ax.plot([x * Lz / U for x in v], z, "-", color=c, lw=1.0, label=label)
                else:
                    ax.plot(v, z, "-", color=c, lw=1.0, marker=".", ms=3, label=label)
    xl = {"velocity": r"$u_x/U_{wall}$" if args.normalise else r"$u_x$ (m/s)",
          "shear_rate": r"$\dot\gamma_p L_z/U_{wall}$" if args.normalise else r"$\dot\gamma_p$ (1/s)",
          "phi": r"$\phi$", "eta": r"$\eta_{r,local}$"}
    for ax, (name, _) in zip(axes, panels):
        ax.set_xlabel(xl[name])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$z/L_z$" if args.normalise else r"$z$ ($\mu$m)")
    axes[0].legend(fontsize=7)
    if len(data) > 1:
        axes[-1].legend(fontsize=7)
    fig.suptitle("z-profiles (time-averaged, profiles.csv)", fontsize=10)
    fig.tight_layout()
    d = os.path.dirname(args.out)
    if d:
        os.makedirs(d, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        fig.savefig(f"{args.out}.{ext}", dpi=150, bbox_inches="tight")
        paths.append(f"{args.out}.{ext}")
    print("wrote " + ", ".join(paths))


if __name__ == "__main__":
    main()
