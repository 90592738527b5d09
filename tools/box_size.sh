#!/usr/bin/env bash
# Box-size test (issue 6): phi = 0.55, mu = 1, resolved fluid (examples/box_size/base.toml) in
#   Lz = 180 um (30 a), 360 um (61 a) and 720 um (122 a) with 60 x 60 um lateral, and 120 x 120 um
#   lateral at Lz = 180 and 360 um;
# 30 um fluid cells throughout. Resumable (finished runs skipped, interrupted ones restarted).
#   tools/box_size.sh [OUT]      (default out/box_size; one run at a time, one thread)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${1:-out/box_size}
[ -x build/default/slurry ] || ./run build default >/dev/null
run() {  # name size cells
  local dir=$out/$1
  if [ -f "$dir/summary.json" ]; then echo "$1: done"; return; fi
  local args=(examples/box_size/base.toml --out "$dir" --threads 1 --quiet --set "domain.size=$2" --set "domain.cells=$3")
  [ -f "$dir/checkpoint.h5" ] && args+=(--restart)
  echo "$1: running"
  ./build/default/slurry run "${args[@]}" > "$dir.log" 2>&1 || echo "$1: failed (see $dir.log)"
}
mkdir -p "$out"
run Lz180 '["60 um", "60 um", "180 um"]' '[2, 2, 6]'
run Lz360 '["60 um", "60 um", "360 um"]' '[2, 2, 12]'
run L120_Lz180 '["120 um", "120 um", "180 um"]' '[4, 4, 6]'
run Lz720 '["60 um", "60 um", "720 um"]' '[2, 2, 24]'
run L120_Lz360 '["120 um", "120 um", "360 um"]' '[4, 4, 12]'
for r in Lz180 Lz360 Lz720 L120_Lz180 L120_Lz360; do
  f=$out/$r/summary.json
  [ -f "$f" ] && /usr/bin/python3 -c "import json,sys; j=json.load(open('$f')); print('$r', j['n_particles'], 'eta_r %.4g +- %.2g' % (j['eta_r'], j['eta_r_err'] or 0), 'wall %.4g' % j['eta_r_wall'], 'bottom %.4g' % j['eta_r_wall_bottom'])"
done
