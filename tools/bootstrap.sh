#!/usr/bin/env bash
# Installs what is missing (Debian 12, as root), configures and builds spancal in build/.
# Idempotent: a second run installs nothing and rebuilds only what changed.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${SPANCAL_BUILD_DIR:-$top/build}

mapfile -t wanted < <(grep -vE '^\s*(#|$)' "$top/tools/debian-packages.txt")
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "spancal: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "spancal: missing Debian packages and not root; run as root or install them:" >&2
    echo "  apt-get install ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# ccache: key on paths relative to the checkout, so a fresh clone elsewhere (CI) reuses the cache.
export CCACHE_BASEDIR="$top" CCACHE_NOHASHDIR=true

"$top/tools/check-disk.sh" "$build"

jobs=$(nproc)
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPANCAL_WERROR=ON ${SPANCAL_CMAKE_ARGS:-}
# SPANCAL_BUILD_TARGETS: only these (tools/demo.sh builds only what the demo needs).
cmake --build "$build" -j "$jobs" ${SPANCAL_BUILD_TARGETS:+--target $SPANCAL_BUILD_TARGETS}
