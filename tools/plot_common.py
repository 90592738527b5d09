"""Helpers shared by the figure scripts in tools/ (plot_fig2.py, plot_fig3.py)."""
import csv
import os


def read_csv(path):
    """Columns of a slurry CSV as lists of floats (lines starting with '#' skipped; empty cells NaN)."""
    with open(path) as f:
        rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    return {k: [float(r[k]) if r[k] != "" else float("nan") for r in rows] for k in rows[0]}


def save_png_svg(fig, prefix, dpi):
    """Writes PREFIX.png and PREFIX.svg (creating the folder); returns both paths."""
    os.makedirs(os.path.dirname(prefix) or ".", exist_ok=True)
    paths = [f"{prefix}.{ext}" for ext in ("png", "svg")]
    for p in paths:
        fig.savefig(p, dpi=dpi)
    return paths
