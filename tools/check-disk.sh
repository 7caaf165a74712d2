#!/usr/bin/env bash
# Usage: tools/check-disk.sh BUILD_DIR. Exits 1 with a message when the file system that holds (or
# will hold) BUILD_DIR has too little free space for a build: a nearly full disk otherwise fails
# deep in the build, at `ar` or `ld` (No space left on device). A RelWithDebInfo tree from
# nothing takes 2.7–2.9 GB (README.md): the limit, 3 GB (1 GB for an incremental build, BUILD_DIR
# already configured), sits just above that on purpose — a refusal must never stop a build that
# would have fitted; it only says early and plainly what ENOSPC would say late.
set -euo pipefail
build=${1:?usage: check-disk.sh BUILD_DIR}
need_mb=3072
[ -f "$build/CMakeCache.txt" ] && need_mb=1024
probe=$build
while [ ! -d "$probe" ]; do probe=$(dirname "$probe"); done
free_mb=$(($(df -Pk "$probe" | awk 'NR == 2 { print $4 }') / 1024))
if ((free_mb < need_mb)); then
  echo "spancal: only $free_mb MB free on the file system of $build; the build needs about" \
    "$need_mb MB. Free space there or set SPANCAL_BUILD_DIR to a folder on another disk." >&2
  exit 1
fi
