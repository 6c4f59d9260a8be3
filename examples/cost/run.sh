#!/usr/bin/env bash
# The sweeps committed in this folder (each resumes if interrupted). From the repository root:
#   bash examples/cost/run.sh
set -euo pipefail
gi=${GI:-target/release/gi}
scene=examples/cost/planet.toml
"$gi" cost "$scene" --vary opening_angle=0.3,0.5,0.7,0.9 --reference opening_angle=0.3 --until 600 --out out/cost/theta
"$gi" cost "$scene" --vary neighbours=40,60,80,120 --reference neighbours=120 --until 600 --out out/cost/neighbours
"$gi" cost "$scene" --vary energy=classic,isph --vary surface_correction=true,false --reference energy=isph,surface_correction=true --until 600 --out out/cost/isph_correction
mkdir -p examples/cost/results
for s in theta neighbours isph_correction; do
  cp "out/cost/$s/report.md" "examples/cost/results/$s.md"
  cp "out/cost/$s/cost.json" "examples/cost/results/$s.json"
  for png in out/cost/$s/*_vs_wall.png; do cp "$png" "examples/cost/results/${s}_$(basename "$png")"; done
done
