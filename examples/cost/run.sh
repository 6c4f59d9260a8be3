#!/usr/bin/env bash
# The sweeps committed in this folder (each resumes if interrupted). From the repository root:
#   bash examples/cost/run.sh
set -euo pipefail
gi=${GI:-target/release/gi}
scene=examples/cost/planet.toml
"$gi" cost "$scene" --vary opening_angle=0.3,0.5,0.7,0.9 --reference opening_angle=0.3 --until 600 --out out/cost/theta
# The relative-error opening criterion under θ ≤ 0.9, against the θ sweep above.
"$gi" cost "$scene" --vary opening_angle=0.9 --vary physics.gravity_tolerance=0.001,0.003,0.01 --reference opening_angle=0.3 --until 600 --out out/cost/gravity_tolerance
"$gi" cost "$scene" --vary neighbours=40,60,80,120 --reference neighbours=120 --until 600 --out out/cost/neighbours
"$gi" cost "$scene" --vary energy=classic,isph --vary surface_correction=true,false --reference energy=isph,surface_correction=true --until 600 --out out/cost/isph_correction
# Scaling of the cost per step with N and threads (global steps, so every step moves all).
"$gi" cost "$scene" --vary particles=1,3,10,30 --vary threads=1,2 --vary time_steps=global --reference particles=30,threads=2,time_steps=global --until 120 --out out/cost/scaling
# The same from 1e5 to 3e6 over one to three steps, and 1e7 for one step (memory).
"$gi" cost "$scene" --vary particles=10,30,100,300 --vary time_steps=global --reference particles=300,time_steps=global --until 3 --out out/cost/scaling_large
"$gi" cost "$scene" --vary particles=1000 --vary time_steps=global --until 0.5 --out out/cost/memory_1e7
# The Rankine–Hugoniot error of 4 km/s slabs against the neighbour number.
"$gi" cost examples/cost/slabs.toml --vary neighbours=40,60,80,120 --reference neighbours=120 --until 2.2 --out out/cost/slabs
# The Courant conditions, and the signal velocity's approach weight, on the quiet planet
# (ISPH and classic) and the 4 km/s slabs.
"$gi" cost "$scene" --vary energy=isph,classic --vary courant_condition=viscous,signal_velocity --vary courant_approach_weight=3,10 --reference energy=classic,courant_condition=viscous,courant_approach_weight=10 --until 600 --out out/cost/courant
"$gi" cost examples/cost/slabs.toml --vary courant_condition=viscous,signal_velocity --vary courant_approach_weight=3,10 --reference courant_condition=viscous,courant_approach_weight=10 --until 2.2 --out out/cost/courant_slabs
# Simulation 1 from 1e4 to 1e6 particles: the approach (120 s, 15 min before contact) at
# every N, and the first hour, through the contact, at 1e4 and 3e4.
"$gi" cost examples/sim1/scene.toml --vary particles=0.1,0.3,1,3,10 --reference particles=10 --until 120 --out out/cost/sim1_n
"$gi" cost examples/sim1/scene.toml --vary particles=0.1,0.3 --reference particles=0.3 --until 3600 --out out/cost/sim1_first_hour
mkdir -p examples/cost/results
for s in theta gravity_tolerance neighbours isph_correction scaling scaling_large memory_1e7 slabs courant courant_slabs sim1_n sim1_first_hour; do
  cp "out/cost/$s/report.md" "examples/cost/results/$s.md"
  cp "out/cost/$s/cost.json" "examples/cost/results/$s.json"
  for png in out/cost/$s/*_vs_wall.png; do cp "$png" "examples/cost/results/${s}_$(basename "$png")"; done
done
