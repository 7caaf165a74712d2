#!/usr/bin/env bash
# The main job on the embedded default: install, build, then run a full calibration session
# on simulated cameras and print the error against the known rig.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$top/tools/bootstrap.sh"
build=${SPANCAL_BUILD_DIR:-$top/build}
out=${SPANCAL_DEMO_DIR:-$top/out/demo-session}
rm -rf "$out"
"$build/daemon/cli/spancal" simulate rod --out "$out" --seed 1 --cameras 2 --placements 3
"$build/daemon/cli/spancal" solve "$out"
"$build/daemon/cli/spancal" compare "$out"
