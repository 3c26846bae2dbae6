#!/bin/sh
# Seed 000 Table 4 / Table 5 / Fig. 15: ONE `clonk sweep` over the six
# Case 2 runs 8-13 (load-case axis) and the five lashes 2-10 degrees of
# pinion rotation (backlash = r3 * lash, r3 = 0.0325607 m of
# models/clunk_rig_case2.toml), timed, then compared cell by cell with the
# paper by examples/rig_table4.rs.
#
# Run from the repository root: benches/table4_sweep.sh [OUT.h5]
# RAYON_NUM_THREADS sets the worker count (default: all cores).
set -eu
out=${1:-out/table4.h5}
mkdir -p "$(dirname "$out")"
cargo build --release -q --bin clonk --example rig_table4
target=${CARGO_TARGET_DIR:-target}
r3=0.0325607
lash=$(awk -v r3=$r3 'BEGIN { pi = atan2(0, -1); s = "";
  for (d = 2; d <= 10; d += 2) { s = s (d > 2 ? "," : "") sprintf("%.9g", r3 * d * pi / 180) }
  print s }')
# The rig's stiff, undamped mesh (c34 = 0) bounces: every flank closure is
# followed 1.6-2 ms later by a second one on the same flank. A same-side
# closure within 20 ms of the previous one is a rebound of that impact (one
# clunk). The sweep reports the longest merged rebound gap and the shortest
# gap between impacts, so the choice can be checked to be inside the gap.
rebound=${REBOUND:-0.02}
metrics=""
for m in impacts impacts_single impacts_double solution_code effective_pp_accel \
         first_impact_time impact_gap_min rebound_gap_max pp:S1 pp:S2 pp:S3 pp:D1.1 pp:D1.2 pp:D2.1 pp:D2.2; do
  metrics="$metrics --metric $m"
done
start=$(date +%s.%N)
# shellcheck disable=SC2086
"$target/release/clonk" sweep models/clunk_rig_case2.toml \
  --case run8,run9,run10,run11,run12,run13 \
  --over "gear_pair.final_drive.backlash=$lash" --rebound "$rebound" \
  $metrics --out "$out" > "$out.txt"
end=$(date +%s.%N)
tail -n 1 "$out.txt"
awk -v a="$start" -v b="$end" 'BEGIN { printf "sweep wall time (incl. process start): %.2f s\n", b - a }'
"$target/release/examples/rig_table4" "$out"
