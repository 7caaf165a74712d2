#!/usr/bin/env bash
# The main job on the embedded default: install what is missing, build, then run the
# calibration service (spancald's code, in one process: spancald-demo) on in-process Aravis fake
# cameras rendering a known rig, through a whole session driven by a scripted GPIO sequence
# (start button, foot switch) to a committed extrinsics file, and print the error of every
# camera against the rig it rendered (mm and arcsec). No systemd, no /run: everything is written
# under out/demo-daemon/. Extra arguments go to spancald-demo, e.g. `--method L`,
# `--cameras 4 --seed 1`, `--placements 5`.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# The build's ~70 lines of CMake output go to a log; shown only when the build fails.
mkdir -p "$top/out"
log="$top/out/demo-build.log"
echo "spancal demo: installing what is missing and building (log: $log)…"
if ! "$top/tools/bootstrap.sh" >"$log" 2>&1; then
  tail -40 "$log"
  echo "spancal demo: the build failed; whole log: $log" >&2
  exit 1
fi
build=${SPANCAL_BUILD_DIR:-$top/build}
out=${SPANCAL_DEMO_DIR:-$top/out/demo-daemon}
rm -rf "$out"
"$build/daemon/spancald/spancald-demo" --out "$out" "$@"
