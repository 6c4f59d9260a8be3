#!/usr/bin/env bash
# The main job: builds gi and runs the most complete job it has today, writing to out/:
# the Tillotson region diagrams of every built-in material, an EOS table, the paper's
# 0.997 M⊕ granite target as a BALLIC planet of 1e5 particles with its profile and its
# density check (the paper's Fig. 4), and a summary of a SWIFT snapshot.
# (When `gi sim` lands, this runs the built-in Moon-forming impact instead.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --bin gi
gi=target/release/gi
mkdir -p out
for m in granite basalt iron ice olivine water; do
  "$gi" eos --material "$m" --plot "out/regions_$m.png"
done
"$gi" eos --material granite --csv --density-range 27,8100 --energy-range 1e3,1e8 --points 50 > out/granite_eos.csv
"$gi" eos --material granite --density 3000 --energy 1e6
"$gi" planet --layer granite:1.0 --mass 0.997 --particles 100000 \
  --surface-temperature 2000 --surface-pressure 1e5 \
  --out out/target.h5 --profile-out out/target_profile.csv --plot out/target_profile.png
"$gi" ic-quality out/target.h5 --plot out/target_density.png
swift=../shared/data/swift/swift_impact_n14k_t5400s.hdf5
if [ -f "$swift" ]; then
  "$gi" info "$swift"
fi
echo "main job: wrote out/regions_*.png, out/granite_eos.csv, out/target.h5 and its figures"
