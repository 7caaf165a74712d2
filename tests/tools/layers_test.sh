#!/usr/bin/env bash
# cmake/check_layers.cmake: the checkout keeps the layers, and a tree with an upward include, a
# daemon include from calib/, an include of a floor its CMakeLists.txt does not use, or a folder
# not in the list is refused naming the file.
set -euo pipefail
root=$1
script=$root/cmake/check_layers.cmake
cmake -DROOT="$root" -P "$script"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
refused() {  # refused <what> <expected message>: the fixture in $tmp/t is refused with it
  local out
  if out=$(cmake -DROOT="$tmp/t" -P "$script" 2>&1); then
    echo "FAIL: $1 was accepted"; exit 1
  fi
  if ! grep -qF "$2" <<<"$out"; then
    echo "FAIL: $1 refused without naming it:"; echo "$out"; exit 1
  fi
  echo "ok: $1 refused"
}
fixture() {
  rm -rf "$tmp/t"
  mkdir -p "$tmp/t/calib/core" "$tmp/t/calib/target" "$tmp/t/calib/rod" "$tmp/t/acquire"
  printf 'spancal_calib_floor(rod SOURCES fine.cpp USES core)\n' >"$tmp/t/calib/rod/CMakeLists.txt"
}
fixture
printf '#include "calib/rod/rod_solver.hpp"\n' >"$tmp/t/calib/core/pose.cpp"
refused "an upward include" "calib/core/pose.cpp: includes calib/rod/rod_solver.hpp: calib/rod is above calib/core"
fixture
printf '#include "daemon/common/config.hpp"\n' >"$tmp/t/calib/rod/x.hpp"
refused "a daemon include from calib/" "calib/rod/x.hpp: includes daemon/common/config.hpp"
fixture
printf '#include "daemon/spancald/service.hpp"\n' >"$tmp/t/acquire/rig.cpp"
refused "a daemon include from acquire/" "acquire/rig.cpp: includes daemon/spancald/service.hpp"
fixture
printf '#include "acquire/camera_rig.hpp"\n' >"$tmp/t/calib/rod/y.cpp"
refused "an acquire include from calib/" "calib/rod/y.cpp: includes acquire/camera_rig.hpp"
fixture
mkdir -p "$tmp/t/calib/misc"
printf '#include "calib/core/pose.hpp"\n' >"$tmp/t/calib/misc/z.cpp"
refused "a folder not in the layers" "calib/misc/z.cpp: calib/misc is not in"
fixture
printf '#include "calib/target/circle_grid_target.hpp"\n' >"$tmp/t/calib/rod/z.cpp"
refused "an include of a floor the CMakeLists does not use" \
  "calib/rod/z.cpp: includes calib/target/circle_grid_target.hpp: calib/rod/CMakeLists.txt does not list target in its USES"
fixture
printf 'spancal_calib_floor(target SOURCES t.cpp USES core rod)\n' >"$tmp/t/calib/target/CMakeLists.txt"
refused "a floor using one above it" "calib/target/CMakeLists.txt: USES rod, which is not a floor below target"
fixture
printf '#include "calib/core/pose.hpp"\n' >"$tmp/t/calib/rod/fine.cpp"
cmake -DROOT="$tmp/t" -P "$script" >/dev/null
echo "ok: a downward include accepted"
