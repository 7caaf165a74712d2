#!/usr/bin/env bash
# The whole test suite: install what is missing, build, run every test with CTest.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$top/tools/bootstrap.sh"
build=${SPANCAL_BUILD_DIR:-$top/build}
cd "$build"
ctest --output-on-failure -j "$(nproc)" "$@"
