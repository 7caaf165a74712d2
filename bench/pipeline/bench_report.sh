#!/bin/bash
# `spancal report` on a solved session (read solution.json, build and write the report) against
# `spancal solve` of the same session and `spancal report` of it without solution.json (it
# solves first): wall-clock medians of REPEAT runs of the real binary (docs/performance.md,
# issue 19: the report must take at most 10 % of the solve's time). Not a test.
#
#   bench/pipeline/bench_report.sh [SPANCAL] [REPEAT] [-- simulate options...]
#   bench/pipeline/bench_report.sh build/daemon/cli/spancal 5 -- line --cameras 3 --placements 8
set -euo pipefail
spancal=${1:-build/daemon/cli/spancal}
repeat=${2:-5}
shift $(($# < 2 ? $# : 2))
[[ ${1:-} == -- ]] && shift
sim=("$@")
[[ ${#sim[@]} -gt 0 ]] || sim=(line --cameras 3 --placements 8)
[[ -x $spancal ]] || { echo "no spancal binary at $spancal (build the target spancal)" >&2; exit 2; }

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
s=$dir/s
"$spancal" simulate "${sim[@]}" --out "$s" >/dev/null

# Median wall-clock and CPU (user + system) seconds of REPEAT runs of the command given (its
# output to $dir/out): "wall cpu".
median() {
  local w=() c=()
  for ((i = 0; i < repeat; ++i)); do
    local TIMEFORMAT='%R %U %S' t
    t=$({ time "$@" >"$dir/out" 2>&1; } 2>&1) || { cat "$dir/out" >&2; exit 1; }
    read -r real user sys <<<"$t"
    w+=("$real")
    c+=("$(echo "$user + $sys" | bc -l)")
  done
  local mid=$(((repeat + 1) / 2))
  echo "$(printf '%s\n' "${w[@]}" | sort -g | sed -n "${mid}p") $(printf '%s\n' "${c[@]}" | sort -g | sed -n "${mid}p")"
}

read -r solve solve_cpu <<<"$(median "$spancal" solve "$s")"
read -r report report_cpu <<<"$(median "$spancal" report "$s")"
grep -q "solving the session" "$dir/out" && { echo "spancal report solved" >&2; exit 1; }
read -r noimg noimg_cpu <<<"$(median "$spancal" report --no-images "$s")"
read -r start start_cpu <<<"$(median "$spancal" --version)"
mv "$s/solution.json" "$dir/solution.json"
read -r unsolved unsolved_cpu <<<"$(median "$spancal" report "$s")"
grep -q "no solution.json: solving the session" "$dir/out" || { echo "did not solve" >&2; exit 1; }
mv "$dir/solution.json" "$s/solution.json"

views=$(grep -c '"image"' "$s/session.json")
pct() { echo "100 * $1 / $2" | bc -l; }
echo "spancal simulate ${sim[*]}: $views views; median of $repeat runs, wall s (CPU s)"
echo
echo "| command | wall s | CPU s | of the solve's wall / CPU |"
echo "|---|---|---|---|"
row() { printf '| %s | %.3f | %.3f | %.1f %% / %.1f %% |\n' "$1" "$2" "$3" "$(pct "$2" "$solve")" \
  "$(pct "$3" "$solve_cpu")"; }
row "spancal solve" "$solve" "$solve_cpu"
row "spancal report (solution.json)" "$report" "$report_cpu"
row "spancal report --no-images (solution.json)" "$noimg" "$noimg_cpu"
row "spancal report (no solution.json: solves)" "$unsolved" "$unsolved_cpu"
row "spancal --version (process start)" "$start" "$start_cpu"
