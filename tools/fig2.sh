#!/usr/bin/env bash
# The paper's Fig. 2 in a reduced box (examples/fig2/): phi = 0.48 and 0.58, resolved fluid.
# Resumable: a finished run is skipped, an interrupted one continues from its checkpoint.
#   tools/fig2.sh [OUT]          (default out/fig2; both runs at once, one thread each)
#   /usr/bin/python3 tools/plot_fig2.py OUT docs/img/fig2
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${1:-out/fig2}
[ -x build/default/slurry ] || ./run build default >/dev/null  # built once; rebuild by hand after changes
for phi in 0.48 0.58; do
  dir=$out/phi$phi
  if [ -f "$dir/summary.json" ]; then echo "phi $phi: done ($dir)"; continue; fi
  args=(examples/fig2/phi$phi.toml --out "$dir" --threads 1 --quiet)
  [ -f "$dir/checkpoint.h5" ] && args+=(--restart)
  echo "phi $phi: running into $dir ${args[*]: -1}"
  ./build/default/slurry run "${args[@]}" > "$out.phi$phi.log" 2>&1 &
done
wait
for phi in 0.48 0.58; do tail -3 "$out.phi$phi.log" 2>/dev/null || true; done
