#!/bin/sh
# Checks the example units of systemd/ (spancal-commit-hook.path and .service): `systemd-analyze
# verify` is clean for both, the path unit watches the default [output] dir (what a commit
# changes once, tests/daemon/test_commit_revision.cpp) and starts the service. Exit 77 (CTest SKIP) where systemd-analyze is absent;
# under CI=true that is a failure.
set -eu
SRC=$1            # the systemd/ folder
BREAK=${2:-}      # "break": the negative control, a relative PathChanged= must be caught
if ! command -v systemd-analyze >/dev/null 2>&1; then
  if [ "${CI:-}" = true ]; then echo "FAIL: systemd-analyze is not installed (CI=true)"; exit 1; fi
  echo "SKIP: systemd-analyze is not installed; the example units were not checked"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$SRC/spancal-commit-hook.path" "$SRC/spancal-commit-hook.service" "$work/"
if [ "$BREAK" = break ]; then sed -i 's|^PathChanged=/|PathChanged=|' "$work/spancal-commit-hook.path"; fi
out=$(cd "$work" && systemd-analyze verify --man=no ./spancal-commit-hook.path ./spancal-commit-hook.service 2>&1) || {
  echo "FAIL: systemd-analyze verify:"; echo "$out"; exit 1; }
if [ -n "$out" ]; then echo "FAIL: systemd-analyze verify is not clean:"; echo "$out"; exit 1; fi
echo "verify: clean"
for key in 'PathChanged=/var/lib/spancald/extrinsics' 'Unit=spancal-commit-hook.service'; do
  grep -q "^$key\$" "$SRC/spancal-commit-hook.path" || { echo "FAIL: the path unit lacks $key"; exit 1; }
done
grep -q '^SupplementaryGroups=spancal-read$' "$SRC/spancal-commit-hook.service" \
  || { echo "FAIL: the service does not run in group spancal-read"; exit 1; }
echo "PASS"
