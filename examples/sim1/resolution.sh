#!/usr/bin/env bash
# The paper's Figs. 9 and 10 from runs of resolution_*.toml, at their last snapshot (2.66 h
# after contact): density slices 0 to 2.7 g cm⁻³ and a zoom on the arm, u–ρ diagrams of the
# arm and of the impactor remnant, the bound masses by origin (the remnant's target
# material), and a `gi converge` report across all the runs.
# Usage: resolution.sh RUN_DIR... (e.g. runs/sim1-2.2e4 runs/sim1-1e5 runs/sim1-8e5); GI=path.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: resolution.sh RUN_DIR..." >&2; exit 2; }
gi=${GI:-target/release/gi}
out=$(cd "$(dirname "$0")" && pwd)/resolution
mkdir -p "$out"
for run in "$@"; do
  n=$(basename "$run")
  last=$(ls "$run"/snap_*.h5 | sort | tail -n 1)
  fig9=(--field density --slice z --range 0,2700 --scale linear --pixels 500)
  "$gi" render "$last" "${fig9[@]}" --width 1.2e8 --out "$out/density_$n.png"
  "$gi" render "$last" "${fig9[@]}" --zoom arm --out "$out/density_arm_$n.png" ||
    echo "$n: no arm to zoom on at $last"
  for region in arm remnant; do
    "$gi" phase-plot "$last" --region "$region" --out "$out/phase_${region}_$n.png" ||
      echo "$n: no $region at $last"
  done
  "$gi" analyze bound "$last" > "$out/bound_$n.txt"
done
if [ $# -ge 2 ]; then
  "$gi" converge "$@" --out "$out/converge" > /dev/null
fi
echo "wrote $out"
