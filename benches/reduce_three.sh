#!/usr/bin/env bash
# Times `clonk reduce` of the three tubes of models/ (the goal: all three
# under 10 s on the project's 2-core machine), best of N runs per tube, and
# with --general the sparse path once for the ratio in the same session.
# Honours CARGO_TARGET_DIR for where the release binary is.
#
#   benches/reduce_three.sh [--runs N] [--general]
#
# Prints per tube the best wall time of the reduction (from clonk's own
# "time" line and the whole process), and the sum over the three.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=3
general=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --general) general=1; shift ;;
    *) echo "usage: $0 [--runs N] [--general]" >&2; exit 2 ;;
  esac
done
cargo build --release -q --bin clonk
bin="${CARGO_TARGET_DIR:-target}/release/clonk"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
best_of() { # tube, extra args → best "total with I/O" seconds
  local tube=$1; shift
  local best=""
  for _ in $(seq "$runs"); do
    local t
    t=$("$bin" reduce "models/${tube}_tube.toml" --out "$out/$tube.se.h5" "$@" \
        | sed -n 's/.*total with I\/O \([0-9.]*\) s.*/\1/p')
    if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
  done
  echo "$best"
}
sum=0
for tube in front middle rear; do
  t=$(best_of "$tube")
  printf '%-7s harmonic path  %6.2f s (best of %d)\n' "$tube" "$t" "$runs"
  sum=$(awk "BEGIN{print $sum + $t}")
done
printf 'all three        %6.2f s  (goal: under 10 s)\n' "$sum"
if [ "$general" = 1 ]; then
  gsum=0
  runs=1
  for tube in front middle rear; do
    t=$(best_of "$tube" --no-cyclic)
    printf '%-7s general path   %6.2f s\n' "$tube" "$t"
    gsum=$(awk "BEGIN{print $gsum + $t}")
  done
  printf 'all three        %6.2f s general / %.2f s harmonic = %.1fx\n' "$gsum" "$sum" "$(awk "BEGIN{print $gsum / $sum}")"
fi
