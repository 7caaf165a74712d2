#!/bin/sh
# Checks the files in systemd/, in two parts (two CTest entries):
#   units:       `systemd-analyze verify` is clean, the exposure score of
#                `systemd-analyze security --offline=true` is at most $MAX_EXPOSURE, the unit
#                keeps the properties the service relies on, the udev rule gives the gpiochips
#                to group gpio;
#   permissions: sysusers.d and tmpfiles.d applied to an empty root give the users, groups and
#                folders with their modes, and processes with those credentials can (or cannot)
#                read a committed file (needs root, systemd-sysusers, systemd-tmpfiles, setpriv).
# A part that lacks what it needs: cannot_run (tests/support/cannot_run.sh) fails under CI and
# exits 77 (CTest: Skipped) elsewhere.
set -eu
SRC=$1            # the systemd/ folder
EXEC=$2           # an existing executable to stand in for /usr/bin/spancald
MAX_EXPOSURE=${3:-2.5}
PART=${4:-units}  # units | permissions
. "$(dirname "$0")/../support/cannot_run.sh"

case "$PART" in
  units)
    command -v systemd-analyze >/dev/null 2>&1 ||
      cannot_run "systemd-analyze is not installed (Debian package systemd); the unit files were not checked"
    ;;
  permissions)
    for tool in systemd-sysusers systemd-tmpfiles setpriv; do
      command -v "$tool" >/dev/null 2>&1 ||
        cannot_run "$tool is not installed; sysusers.d, tmpfiles.d and the file permissions were not checked"
    done
    [ "$(id -u)" = 0 ] ||
      cannot_run "needs root (chown, setpriv to other uids); sysusers.d, tmpfiles.d and the file permissions were not checked"
    ;;
  *) echo "FAIL: unknown part '$PART' (units | permissions)"; exit 1 ;;
esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [ "$PART" = units ]; then
  # verify: the unit as shipped, with ExecStart pointed at a file that exists here.
  sed "s|^ExecStart=/usr/bin/spancald|ExecStart=$EXEC|" "$SRC/spancald.service" > "$work/spancald.service"
  out=$(cd "$work" && systemd-analyze verify --man=no ./spancald.service 2>&1) || {
    echo "FAIL: systemd-analyze verify:"; echo "$out"; exit 1; }
  if [ -n "$out" ]; then echo "FAIL: systemd-analyze verify is not clean:"; echo "$out"; exit 1; fi
  echo "verify: clean"

  sec=$(cd "$work" && systemd-analyze security --offline=true ./spancald.service 2>&1) || true
  score=$(echo "$sec" | sed -n 's/.*Overall exposure level for spancald.service: \([0-9.]*\).*/\1/p')
  if [ -z "$score" ]; then echo "FAIL: no exposure score in:"; echo "$sec" | tail -5; exit 1; fi
  echo "security: exposure $score (limit $MAX_EXPOSURE)"
  awk -v s="$score" -v m="$MAX_EXPOSURE" 'BEGIN { exit !(s <= m) }' || {
    echo "FAIL: exposure $score > $MAX_EXPOSURE"; echo "$sec" | grep '✗'; exit 1; }

  # The unit must keep the properties the service relies on.
  for key in 'Type=notify' 'User=spancal' 'ProtectSystem=strict' 'StateDirectory=spancald' \
             'RuntimeDirectory=spancald' 'DevicePolicy=closed' 'DeviceAllow=char-gpiochip rw' \
             'CapabilityBoundingSet=CAP_NET_RAW' 'WatchdogSec=' 'LimitNOFILE=' \
             'StateDirectoryMode=0751'; do
    grep -q "^$key" "$SRC/spancald.service" || { echo "FAIL: spancald.service lacks $key"; exit 1; }
  done
  if grep -q '^PrivateDevices=yes' "$SRC/spancald.service"; then
    echo "FAIL: PrivateDevices=yes hides /dev/gpiochip*"; exit 1; fi

  grep -q 'SUBSYSTEM=="gpio", KERNEL=="gpiochip\[0-9\]\*", GROUP="gpio", MODE="0660"' "$SRC/60-spancal-gpio.rules" \
    || { echo "FAIL: udev rule does not give gpiochips to group gpio"; exit 1; }
  echo "PASS"
  exit 0
fi

# sysusers + tmpfiles into an empty root.
root="$work/root"
mkdir -p "$root/etc" "$root/var/lib"
systemd-sysusers --root="$root" "$SRC/spancal.sysusers.conf"
for name in spancal; do grep -q "^$name:" "$root/etc/passwd" || { echo "FAIL: no user $name"; exit 1; }; done
for name in spancal gpio spancal-read; do grep -q "^$name:" "$root/etc/group" || { echo "FAIL: no group $name"; exit 1; }; done
grep -q '^gpio:.*spancal' "$root/etc/group" || { echo "FAIL: spancal is not in gpio"; exit 1; }
systemd-tmpfiles --root="$root" --create "$SRC/spancal.tmpfiles.conf"
mode=$(stat -c %a "$root/var/lib/spancald/extrinsics")
[ "$mode" = 2750 ] || { echo "FAIL: extrinsics folder mode $mode, expected 2750"; exit 1; }
gid=$(stat -c %g "$root/var/lib/spancald/extrinsics")
want=$(sed -n 's/^spancal-read:x:\([0-9]*\):.*/\1/p' "$root/etc/group")
[ "$gid" = "$want" ] || { echo "FAIL: extrinsics folder gid $gid, expected spancal-read ($want)"; exit 1; }
echo "sysusers + tmpfiles: users, groups and folders as expected"
# The measurement software (a user in spancal-read only) reads a committed file; a user in
# neither group cannot. Real permission checks: a process with those credentials opens it.
svc_uid=$(sed -n 's/^spancal:x:\([0-9]*\):.*/\1/p' "$root/etc/passwd")
chmod 0755 "$work" "$root" "$root/var" "$root/var/lib"
f="$root/var/lib/spancald/extrinsics/extrinsics.yaml"
echo "revision: 1" > "$f"
chown "$svc_uid" "$f"
chmod 0640 "$f"   # output.mode; the group comes from the set-gid folder
[ "$(stat -c %g "$f")" = "$want" ] || chgrp "$want" "$f"
setpriv --reuid=4242 --regid=4242 --groups="$want" cat "$f" >/dev/null 2>&1 \
  || { echo "FAIL: a member of spancal-read cannot read $f"; ls -ld "$root/var/lib/spancald" "$root/var/lib/spancald/extrinsics"; exit 1; }
if setpriv --reuid=4242 --regid=4242 --clear-groups cat "$f" >/dev/null 2>&1; then
  echo "FAIL: a user in neither group can read $f"; exit 1; fi
if setpriv --reuid=4242 --regid=4242 --groups="$want" ls "$root/var/lib/spancald/sessions" >/dev/null 2>&1; then
  echo "FAIL: spancal-read can list the sessions"; exit 1; fi
echo "permissions: spancal-read reads the extrinsics, others cannot, sessions stay private"
echo "PASS"
