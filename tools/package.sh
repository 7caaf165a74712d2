#!/usr/bin/env bash
# Builds the Debian package spancal_<version>_<arch>.deb: a Release build without tests or
# benchmarks in build-package/ (warnings are not errors here, as for any packager), installed
# by CPack's DEB generator with Depends from dpkg-shlibdeps (cmake/packaging.cmake says why
# CPack). Prints the package's path on the last line. Check it with tools/check-package.sh.
#   tools/package.sh [OUTDIR]        (default: out/package)
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${SPANCAL_PACKAGE_BUILD_DIR:-$top/build-package}
out=$(mkdir -p "${1:-$top/out/package}" && cd "${1:-$top/out/package}" && pwd)
export CCACHE_BASEDIR="$top" CCACHE_NOHASHDIR=true
for tool in dpkg-shlibdeps dpkg-deb; do
  command -v "$tool" >/dev/null || { echo "package.sh: $tool missing (apt-get install dpkg-dev)" >&2; exit 1; }
done
mkdir -p "$build"
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSPANCAL_BUILD_TESTS=OFF \
      -DSPANCAL_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX=/usr ${SPANCAL_CMAKE_ARGS:-} >"$build/package-configure.log" \
  || { cat "$build/package-configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target spancald spancal spancal_man -- --no-print-directory \
  | grep -vE '^\[ *[0-9]+%\] (Building|Linking|Built)' || true
test -x "$build/daemon/spancald/spancald" && test -x "$build/daemon/cli/spancal"
# Depends from dpkg-shlibdeps on the built binaries. Run here rather than by CPack: CMake
# 3.25's CPackDeb runs it without the debian/control that dpkg-shlibdeps 1.21 requires.
shl=$(mktemp -d)
mkdir -p "$shl/debian"
printf 'Source: spancal\n\nPackage: spancal\nArchitecture: any\n' >"$shl/debian/control"
deps=$(cd "$shl" && dpkg-shlibdeps -O "$build/daemon/spancald/spancald" "$build/daemon/cli/spancal" \
       | sed -n 's/^shlibs:Depends=//p')
rm -rf "$shl"
[ -n "$deps" ] || { echo "package.sh: dpkg-shlibdeps found no dependencies" >&2; exit 1; }
cmake "$build" -DSPANCAL_DEB_SHLIBS="$deps" >>"$build/package-configure.log"
(cd "$build" && cpack -G DEB -B "$out" >"$build/package-cpack.log" 2>&1) && ! grep -q "CPack Error" "$build/package-cpack.log" \
  || { cat "$build/package-cpack.log"; exit 1; }
rm -rf "$out/_CPack_Packages"
deb=$(ls -t "$out"/spancal_*.deb | head -1)
dpkg-deb --field "$deb" Package Version Architecture Depends Recommends
echo "$deb"
