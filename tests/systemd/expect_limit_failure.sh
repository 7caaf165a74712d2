#!/bin/sh
# Negative control of check_units.sh: with an exposure limit no unit reaches, it must fail at
# that limit (exit 1, "FAIL: exposure X > LIMIT", after "verify: clean"), not for any other
# reason such as a missing file or a broken script. Its skip (exit 77) passes through.
set -u
CHECK=$1  # check_units.sh
SRC=$2    # the systemd/ folder
LIMIT=$3  # an exposure limit the unit does not meet
out=$(sh "$CHECK" "$SRC" /bin/true "$LIMIT" 2>&1)
rc=$?
printf '%s\n' "$out"
[ "$rc" = 77 ] && exit 77
[ "$rc" = 1 ] || { echo "FAIL: check_units.sh exited $rc, expected 1"; exit 1; }
printf '%s\n' "$out" | grep -qx 'verify: clean' \
  || { echo "FAIL: the verify step did not pass before the limit was checked"; exit 1; }
pattern="FAIL: exposure [0-9.]+ > $(printf '%s' "$LIMIT" | sed 's/\./\\./g')"
printf '%s\n' "$out" | grep -Eqx "$pattern" \
  || { echo "FAIL: check_units.sh failed, but not at the exposure limit ($pattern)"; exit 1; }
echo "PASS: refused at the exposure limit $LIMIT, as expected"
