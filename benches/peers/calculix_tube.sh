#!/usr/bin/env bash
# Side by side: the same tube mesh, clamped-clamped, solved by clonk and by
# CalculiX (Debian package calculix-ccx; S4 shells for 4-node meshes, S8R
# for 9-node ones, which ccx expands into C3D8I / C3D20R solids). Prints per-mode frequency differences and the time ratio.
#
#   benches/peers/calculix_tube.sh [--mesh meshes/front_tube.msh]
#       [--fmax 12000] [--count N] [--threads 2] [--general]
#
# Without --count, clonk finds all modes below --fmax (Sturm-checked) and
# CalculiX is asked for the same number of modes up to --fmax. With
# --count N both compute the lowest N modes. clonk solves the clamped tube
# harmonic by harmonic when the mesh is rotationally periodic (as the
# generated tubes are; `--general` forces the one sparse problem).
# Measured (standard front tube, MITC9 40 x 61 written as S8R -> C3D20R,
# 2-core machine otherwise idle, 2026-12-17):
#   --fmax 12000, 164 modes, harmonic path: mean |diff| 0.091 %, max 0.256 %;
#     ratio 83 wall / 72 CPU (clonk 3.7 s, ccx 310 s wall / 392 s CPU).
#   --count 24: mean 0.042 %, max 0.115 %; ratio 10.6 wall / 10.7 CPU.
#   With S8 (C3D20, full integration) ccx is 1-3 % stiff: bending locking
#   through the thin wall (lowest mode 872.2 Hz against 863.5 with S8R).
# Earlier (2026-12-16, MITC4 96 x 147 as S4 -> C3D8I): 162 modes below
#   12 kHz, max 1.67 % (both meshes unconverged), ratio 309 wall / 215 CPU;
#   --fmax 3000 --general: 0.42 %, ratio 3.9 wall / 4.0 CPU (1.6 / 3.8 on
# a shared machine). Times are wall
# clock: clonk from mesh read to frequencies (the example binary, release),
# CalculiX for the whole `ccx` run (deck read, expansion, solve). CPU
# seconds (user + system) are printed too: on a shared machine they are the
# fairer measure of work.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mesh="$root/meshes/front_tube.msh"
fmax=12000
count=""
threads=2
general=()
while [ $# -gt 0 ]; do
  case "$1" in
    --mesh) mesh=$(realpath "$2"); shift 2 ;;
    --fmax) fmax="$2"; shift 2 ;;
    --count) count="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --general) general=(--general); shift ;;
    *) echo "calculix_tube.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
command -v ccx >/dev/null || { echo "calculix_tube.sh: ccx not found (apt-get install -y calculix-ccx)" >&2; exit 1; }

(cd "$root" && cargo build --quiet --release -p clonk-fem --example peer_tube)
bin="$root/target/release/examples/peer_tube"
work=$(mktemp -d "${TMPDIR:-/tmp}/calculix_tube.XXXXXX")
trap 'rm -rf "$work"' EXIT

export RAYON_NUM_THREADS="$threads" OMP_NUM_THREADS="$threads" CCX_NPROC_EQUATION_SOLVER="$threads"
# bash's `time` keyword: wall, user and system seconds of the child.
TIMEFORMAT='%R %U %S'
if [ -n "$count" ]; then want=(--count "$count"); else want=(--fmax "$fmax"); fi
{ time "$bin" clonk "$mesh" "${want[@]}" "${general[@]}" > "$work/clonk.txt"; } 2> "$work/clonk.time"
read -r _ _ dof nmodes t_clonk _ t_eigen < <(grep '^# clonk' "$work/clonk.txt")
read -r _ u_clonk s_clonk < "$work/clonk.time"
c_clonk=$(echo "$u_clonk + $s_clonk" | bc -l)
"$bin" inp "$mesh" "$work/tube.inp" --count "$nmodes" --fmax "$fmax"

{ time (cd "$work" && ccx -i tube > ccx.log 2>&1); } 2> "$work/ccx.time" \
  || { tail -20 "$work/ccx.log" >&2; exit 1; }
read -r t_ccx u_ccx s_ccx < "$work/ccx.time"
c_ccx=$(echo "$u_ccx + $s_ccx" | bc -l)

# Eigenvalue table of the .dat file: MODE NO, EIGENVALUE, rad/time, cycles/time, imag.
awk '/E I G E N V A L U E   O U T P U T/{on=1; next}
     on && /P A R T I C I P A T I O N/{on=0}
     on && NF==5 && $1 ~ /^[0-9]+$/ {print $1, $4}' "$work/tube.dat" > "$work/ccx.txt"

echo "mesh: $mesh"
grep '^# path' "$work/clonk.txt" | sed 's/^# /clonk /'
echo "clonk: $dof DOF, $nmodes modes, wall ${t_clonk} s (eigen solve ${t_eigen} s), CPU ${c_clonk} s"
echo "CalculiX: $(wc -l < "$work/ccx.txt") modes, wall ${t_ccx} s, CPU ${c_ccx} s"
grep -v '^#' "$work/clonk.txt" | join - "$work/ccx.txt" | awk -v tc="$t_clonk" -v tx="$t_ccx" \
  -v cc="$c_clonk" -v cx="$c_ccx" '
  BEGIN { printf "%5s %12s %12s %9s\n", "mode", "clonk_hz", "ccx_hz", "diff_%" }
  { d = 100 * ($2 - $3) / $3; a = d < 0 ? -d : d; if (a > worst) worst = a; s += a; n++
    printf "%5d %12.2f %12.2f %+9.3f\n", $1, $2, $3, d }
  END { if (n) printf "modes compared %d, mean |diff| %.3f %%, max |diff| %.3f %%\n", n, s / n, worst
        printf "time ratio CalculiX / clonk: wall %.1f, CPU %.1f\n", tx / tc, cx / cc }'
