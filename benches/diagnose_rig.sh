#!/usr/bin/env bash
# Whole-job benchmark of `clonk diagnose` on the seed-000 rig (issue 19:
# a 2 s, 5 kHz record in under 60 s on 2 cores). The truth is the rig model
# of run 1 as it is (final-drive friction, seed 000 eq. 3); the nominal
# model is the same file with `final_drive_friction` left out of run 1's
# forces; three channels (driveshaft and axle torque, ring speed) with 2 %
# noise. Prints the verdict and the wall time; the right answer is
# `coulomb_friction` at `ring_bearing` with a coefficient near 0.114.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin clonk >/dev/null
clonk=target/release/clonk
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp models/clunk_rig_case1.toml "$work/truth.toml"
python3 - "$work" <<'PY'
import sys
d = sys.argv[1]
s = open(d + "/truth.toml").read()
old = '"torsion_bar_drag", "final_drive_friction", "static_torque", "added_mass_run1", "friction_hold_run1"]'
new = '"torsion_bar_drag", "static_torque", "added_mass_run1", "friction_hold_run1"]'
assert old in s
open(d + "/nominal.toml", "w").write(s.replace(old, new, 1))
PY
$clonk simulate "$work/truth.toml" --case run1 --out "$work/truth" >/dev/null 2>&1
python3 benches/diagnose_record.py "$work/truth/run.h5" "$work/record.csv" 1 driveshaft_torque,axle_torque,ring_gear_velocity
start=$(date +%s.%N)
$clonk diagnose "$work/nominal.toml" --case run1 --recording "$work/record.csv" --out "$work/out" 2>/dev/null
end=$(date +%s.%N)
python3 -c "print(f'wall time: {$end - $start:.1f} s')"
