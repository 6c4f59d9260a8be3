#!/usr/bin/env bash
# The main job: builds gi and runs the most complete job it has today, writing to out/:
# the Tillotson region diagrams of every built-in material, an EOS table, and a summary of a
# snapshot. (When `gi sim` lands, this runs the built-in Moon-forming impact instead.)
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
swift=../shared/data/swift/swift_impact_n14k_t5400s.hdf5
if [ -f "$swift" ]; then
  "$gi" info "$swift"
fi
echo "main job: wrote out/regions_*.png and out/granite_eos.csv"
