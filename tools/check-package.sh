#!/usr/bin/env bash
# Installs the package on a fresh Debian 12 root and checks it there, as a user's machine
# would see it: debootstrap (minbase) from the host's Debian mirror, `apt-get install
# ./spancal_*.deb` inside a chroot (which must pull every dependency by itself), then
#   - both binaries run (--version), the man pages are there (man -w),
#   - postinst made the user, groups and folders (sysusers, tmpfiles),
#   - `spancald --check` on the installed example configuration is clean,
#   - `systemd-analyze verify` of the installed unit is clean (man pages checked too).
# Root only (debootstrap, chroot). Takes a few minutes (the download dominates); not in the
# default test suite: its output is recorded in docs/install.md.
#   tools/check-package.sh [DEB]     (default: the newest out/package/spancal_*.deb)
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
deb=${1:-$(ls -t "$top"/out/package/spancal_*.deb 2>/dev/null | head -1)}
[ -n "$deb" ] && [ -f "$deb" ] || { echo "check-package: no package; run tools/package.sh" >&2; exit 1; }
deb=$(cd "$(dirname "$deb")" && pwd)/$(basename "$deb")
[ "$(id -u)" = 0 ] || { echo "check-package: needs root (debootstrap, chroot)" >&2; exit 1; }
command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap
# The host's own Debian mirror (its apt sources), so the check uses what this machine may reach.
mirror=${SPANCAL_MIRROR:-$(sed -n 's/^URIs:[[:space:]]*\([^[:space:]]*\).*/\1/p' \
  /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -1)}
[ -n "$mirror" ] || mirror=$(awk '$1 == "deb" { print $2; exit }' /etc/apt/sources.list)
root=${SPANCAL_CHECK_ROOT:-/var/tmp/spancal-check-root}
cache=${SPANCAL_DEBOOTSTRAP_CACHE:-/var/cache/spancal-debootstrap}
mkdir -p "$cache"

cleanup() {
  for m in dev/pts dev proc sys; do mountpoint -q "$root/$m" && umount -l "$root/$m" || true; done
}
trap cleanup EXIT
cleanup
rm -rf "$root"
step() { echo "== $*"; }
step "fresh Debian 12 root: debootstrap --variant=minbase bookworm"
t0=$(date +%s)
debootstrap --variant=minbase --cache-dir="$cache" bookworm "$root" "$mirror" >"$root.debootstrap.log" 2>&1 \
  || { tail -20 "$root.debootstrap.log"; exit 1; }
echo "   $(du -sh "$root" | cut -f1) in $(( $(date +%s) - t0 )) s"
mount -t proc proc "$root/proc"; mount -t sysfs sys "$root/sys"
mount --bind /dev "$root/dev"; mount --bind /dev/pts "$root/dev/pts"
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
cp "$deb" "$root/tmp/"
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8 "$@"; }

step "apt-get update; apt-get install ./$(basename "$deb") (and man-db, to check the man pages)"
in_root apt-get update -qq
t0=$(date +%s)
in_root apt-get install -y -q --no-install-recommends "/tmp/$(basename "$deb")" man-db >"$root.install.log" 2>&1 \
  || { tail -30 "$root.install.log"; exit 1; }
echo "   installed in $(( $(date +%s) - t0 )) s; $(grep -c '^Setting up' "$root.install.log") packages set up"
in_root dpkg-query -W -f='   Depends: ${Depends}\n' spancal | fold -s -w 100

fail=0
check() {  # check NAME COMMAND...: runs it in the root, prints its output, counts failures
  local name=$1; shift
  if out=$(in_root "$@" 2>&1); then echo "ok   $name"; else echo "FAIL $name"; fail=1; fi
  if [ -n "$out" ]; then echo "$out" | sed "s/^/       /"; fi
}
step "checks in the installed root"
check "spancald --version" spancald --version
check "spancal --version" spancal --version
check "man pages" man -w spancald spancal
check "user and groups (postinst: sysusers)" sh -c 'id spancal'
check "state folders (postinst: tmpfiles)" sh -c 'stat -c "%A %U:%G %n" /var/lib/spancald /var/lib/spancald/extrinsics /var/lib/spancald/sessions'
check "sysctl.d, udev rule, sysusers, tmpfiles installed" sh -c 'ls /usr/lib/sysctl.d/60-spancal.conf /usr/lib/udev/rules.d/60-spancal-gpio.rules /usr/lib/sysusers.d/spancal.conf /usr/lib/tmpfiles.d/spancal.conf'
check "spancald --check on the installed example" spancald --config /usr/share/doc/spancal/examples/spancald.toml --check
check "systemd-analyze verify spancald.service" sh -c 'out=$(systemd-analyze verify /usr/lib/systemd/system/spancald.service 2>&1); echo "$out"; [ -z "$out" ]'
check "spancal --help lists the installer's tools" sh -c 'spancal --help | grep -E "^  (cameras|gpio|config)"'
check "spancal cameras runs (discovery on this root's network)" sh -c 'spancal cameras; [ $? -le 1 ]'
if [ $fail = 0 ]; then echo "check-package: all checks passed on a fresh Debian 12 root"; else echo "check-package: FAILED"; fi
exit $fail
