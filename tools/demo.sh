#!/usr/bin/env bash
# The main job on the embedded default: install what is missing, build what the demo needs
# (spancald-demo only), then run the calibration service (spancald's code, in one process:
# spancald-demo) on in-process Aravis fake cameras rendering a known rig, through a whole
# session driven by a scripted GPIO sequence (start button, foot switch) to a committed
# extrinsics file, and print the error of every camera against the rig it rendered (mm and
# arcsec). No systemd, no /run. Ends with one line: PASS or FAIL and the criterion.
#   tools/demo.sh [--out DIR] [spancald-demo arguments: --method L, --cameras 4, --seed 1, …]
# DIR (default out/demo-daemon; new, empty, or a previous demo's) is emptied first and gets everything the demo writes; the build
# log goes to a temporary file, named when the build fails.
set -uo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${SPANCAL_DEMO_DIR:-$top/out/demo-daemon}
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    *) args+=("$1"); shift ;;
  esac
done
criterion="every camera's committed extrinsics within 1 mm and 60 arcsec of the rendered rig"
# Emptied only if it is a demo's own folder (its marker file) or empty: `--out ~` must not
# delete a home directory.
if [[ -e $out && ! -d $out ]]; then
  echo "FAIL: --out $out is not a folder; $criterion not tested"
  exit 2
fi
if [[ -d $out && -n $(ls -A "$out") && ! -f $out/.spancal-demo ]]; then
  echo "FAIL: --out $out is a folder with files that no demo wrote (no .spancal-demo in it): name an empty or new folder; $criterion not tested"
  exit 2
fi
rm -rf "$out"
mkdir -p "$out" && : >"$out/.spancal-demo"
log=$(mktemp "${TMPDIR:-/tmp}/spancal-demo-build.XXXXXX")
echo "spancal demo: installing what is missing and building spancald-demo (log: $log)…"
if ! SPANCAL_BUILD_TARGETS=spancald-demo "$top/tools/bootstrap.sh" >"$log" 2>&1; then
  tail -40 "$log"
  echo "FAIL: the build failed (whole log: $log); $criterion not tested"
  exit 1
fi
rm -f "$log"
build=${SPANCAL_BUILD_DIR:-$top/build}
"$build/daemon/spancald/spancald-demo" --out "$out" "${args[@]}"
rc=$?
if [[ $rc -eq 0 ]]; then
  echo "PASS: $criterion (results in $out)"
else
  echo "FAIL: $criterion: spancald-demo exit $rc, see above (results in $out)"
fi
exit $rc
