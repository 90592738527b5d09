#!/usr/bin/env bash
# Issue 9's comparison: relative viscosity of (i) Lees-Edwards + prescribed flow, (ii) walls +
# prescribed flow and (iii) walls + resolved fluid at phi = 0.45, 0.55, 0.58, mu = 1 and 0,
# non-repulsive, with lubrication.
# Writes OUT/<boundary>_mu<mu>_phi<phi>/ and a table OUT/le_vs_walls.csv. Resumable: finished
# runs (summary.json present) are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/le_vs_walls}
STRAIN=${STRAIN:-6}
FROM=${FROM:-2}
mkdir -p "$OUT"
for mu in 1 0; do
  for phi in 0.45 0.55 0.58; do
    for b in lees-edwards walls resolved; do
      d="$OUT/${b}_mu${mu}_phi${phi}"
      [ -f "$d/summary.json" ] && continue
      if [ "$b" = resolved ]; then model=resolved; boundary=walls; else model=prescribed; boundary=$b; fi
      ./build/default/slurry run --quiet --threads 1 --out "$d" --set fluid.model=$model \
        --set domain.boundary=$boundary --set particles.volume_fraction=$phi --set particles.friction=$mu \
        --set lubrication.enabled=true --set 'domain.size=["60 um","60 um","120 um"]' \
        --set 'domain.cells=[1,1,8]' --set domain.shear_rate=3000 \
        --set run.strain=$STRAIN --set run.average_from=$FROM > "$d.log" 2>&1 || echo "failed: $d"
    done
  done
done
python3 - "$OUT" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
rows = ["model,mu,phi,n_particles,eta_r,eta_r_err,eta_r_wall,contact,lubrication,fluid"]
for d in sorted(out.glob("*_mu*_phi*")):
    f = d / "summary.json"
    if not f.exists():
        continue
    s = json.load(open(f))
    b, mu, phi = d.name.split("_")
    c = s["contributions"]
    rows.append(f'{b},{mu[2:]},{phi[3:]},{s["n_particles"]},{s["eta_r"]:.4g},{s["eta_r_err"] or 0:.2g},'
                f'{s["eta_r_wall"]:.4g},{c["contact"]:.4g},{c["lubrication"]:.4g},{c["fluid"]:.4g}')
(out / "le_vs_walls.csv").write_text("\n".join(rows) + "\n")
print("\n".join(rows))
PY
