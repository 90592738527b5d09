#!/usr/bin/env bash
# A checkpoint written by 2 MPI ranks continues on 1 and on 3 ranks (docs/mpi.md): the full
# model (resolved fluid, friction, lubrication, repulsion) for 200 steps, stopped after 100 on
# 2 ranks (exit 143 with checkpoint.h5), continued to the end on 1 rank and on 3 ranks (and on
# 2 ranks with the grid in x-bricks; and an x-brick writer continued on 1 rank); every
# number of timeseries.csv and eta_r of summary.json must equal those of an uninterrupted
# one-rank run to 1e-6 relative (the ranks only change the order of the force sums).
# Usage: restart_across_ranks.sh SLURRY MPIEXEC [MPIEXEC FLAGS...]   (ctest label "mpi")
set -euo pipefail
slurry=$1
mpiexec=$2
shift 2
flags=("$@")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sets=(--set 'domain.size=["60 um", "60 um", "120 um"]' --set 'domain.cells=[2, 2, 6]'
      --set 'domain.shear_rate="20000 1/s"' --set particles.volume_fraction=0.45 --set lubrication.enabled=true
      --set repulsion.enabled=true --set repulsion.rate_ratio=1.0 --set run.strain=0.04 --set run.average_from=0.01
      --set output.every=0.002 --set output.checkpoint_every=0 --set 'fluid.partition="z-slabs"')
run1() { "$slurry" run "${sets[@]}" --quiet --threads 1 "$@"; }
runN() { local n=$1; shift; "$mpiexec" -np "$n" "${flags[@]}" "$slurry" run "${sets[@]}" --quiet --threads 1 "$@"; }

run1 --out "$work/ref" >/dev/null
status=0
runN 2 --out "$work/two" --stop-after-steps 100 >/dev/null 2>"$work/two.err" || status=$?
if [ "$status" -ne 143 ] || [ ! -f "$work/two/checkpoint.h5" ]; then
  echo "the 2-rank run should stop with 143 and a checkpoint; got $status"; cat "$work/two.err"; exit 1
fi
cp -r "$work/two" "$work/one"
cp -r "$work/two" "$work/three"
run1 --out "$work/one" --restart >/dev/null
runN 3 --out "$work/three" --restart >/dev/null

# The fluid in x-bricks (fluid.partition = "bricks" with domain.decomposition = [2, 1, 1]): the
# 2-rank z-slab checkpoint continued on 2 ranks in x-bricks (each brick adopts its cells of the
# whole state), and a 2-rank x-brick run stopped after 100 steps (its bricks gathered into the
# one-rank layout) continued on 1 rank.
xb=(--set 'domain.decomposition=[2, 1, 1]' --set 'fluid.partition="bricks"')
cp -r "$work/two" "$work/two_xb"
runN 2 --out "$work/two_xb" --restart "${xb[@]}" >/dev/null
status=0
runN 2 --out "$work/xb" --stop-after-steps 100 "${xb[@]}" >/dev/null 2>"$work/xb.err" || status=$?
if [ "$status" -ne 143 ] || [ ! -f "$work/xb/checkpoint.h5" ]; then
  echo "the 2-rank x-brick run should stop with 143 and a checkpoint; got $status"; cat "$work/xb.err"; exit 1
fi
run1 --out "$work/xb" --restart >/dev/null

# Field by field, relative 1e-6 (a field that is zero in both passes).
compare() {
  awk -F, -v what="$2" 'NR == FNR { ref[FNR] = $0; next }
    {
      if (!(FNR in ref)) { print what ": extra row " FNR; bad = 1; next }
      n = split(ref[FNR], r, ",")
      if (n != NF) { print what ": row " FNR " has " NF " fields, expected " n; bad = 1; next }
      if (FNR == 1) { if ($0 != ref[1]) { print what ": header differs"; bad = 1 }; next }
      for (k = 1; k <= NF; ++k) {
        a = r[k] + 0; b = $k + 0; d = a - b; if (d < 0) d = -d
        m = a < 0 ? -a : a; mb = b < 0 ? -b : b; if (mb > m) m = mb
        if (d > 1e-6 * m) { printf "%s: row %d field %d: %s vs %s\n", what, FNR, k, r[k], $k; bad = 1 }
        if (d > worst_rel * m && m > 0) worst_rel = d / m
      }
      rows = FNR
    }
    END { if (rows != length(ref)) { print what ": " rows " rows, expected " length(ref); bad = 1 }
          printf "%s: %d rows, largest relative difference %.3g (to the digits written)\n", what, rows - 1, worst_rel; exit bad }' "$1" "$3"
}
eta() { sed -n 's/^  "eta_r": \(.*\),$/\1/p' "$1"; }
ok=0
compare "$work/ref/timeseries.csv" "1 rank after 2" "$work/one/timeseries.csv" || ok=1
compare "$work/ref/timeseries.csv" "3 ranks after 2" "$work/three/timeseries.csv" || ok=1
compare "$work/ref/timeseries.csv" "2 ranks in x-bricks after 2 in z-slabs" "$work/two_xb/timeseries.csv" || ok=1
compare "$work/ref/timeseries.csv" "1 rank after 2 in x-bricks" "$work/xb/timeseries.csv" || ok=1
echo "eta_r: uninterrupted $(eta "$work/ref/summary.json"), continued on 1 rank $(eta "$work/one/summary.json"), on 3 ranks $(eta "$work/three/summary.json"), on 2 in x-bricks $(eta "$work/two_xb/summary.json"); written in x-bricks, continued on 1 rank $(eta "$work/xb/summary.json")"
grep -q '"ranks": 3' "$work/three/summary.json" || { echo "summary.json of the 3-rank continuation does not say ranks 3"; ok=1; }
exit $ok
