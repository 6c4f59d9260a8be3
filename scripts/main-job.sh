#!/usr/bin/env bash
# The main job: builds gi and runs the built-in small Moon-forming impact (the paper's
# simulation 1 at 22,000 particles, 2 simulated hours), then analyses and pictures it, writing
# to out/: the run (out/sim: snapshots, log.csv, checkpoint), a density slice and a material
# projection of the last snapshot, its bound mass and disc (with the j(r) figure), the u–ρ
# diagram of all particles, a rerun recording of the run, and the Tillotson region diagrams.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --bin gi
gi=target/release/gi
mkdir -p out
"$gi" sim --out out/sim
last=$(ls out/sim/snap_*.h5 | sort | tail -n 1)
"$gi" render "$last" --field density --slice z --out out/impact_density.png
"$gi" render "$last" --field material --project z --out out/impact_material.png
"$gi" analyze bound "$last"
"$gi" analyze disc "$last" --plot out/impact_disc.png
"$gi" phase-plot "$last" --region all --out out/impact_phase.png
"$gi" view out/sim --save out/impact.rrd
for m in granite basalt iron ice olivine water; do
  "$gi" eos --material "$m" --plot "out/regions_$m.png"
done
echo "main job: wrote out/sim/ (snapshots, log.csv), out/impact_*.png, out/impact.rrd, out/regions_*.png"
