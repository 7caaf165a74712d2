#!/usr/bin/env bash
# tools/try-live.sh as a newcomer runs it: the real spancald on three GigE Vision fakes in a
# network namespace, driven through its printed commands: watch, start, confirm per prompt,
# commit, check, history; then SIGTERM stops everything it started (no spancald left on its
# configuration). SIGTERM, not SIGINT: a job started with & by a script has SIGINT ignored, and
# bash cannot trap a signal ignored at its start (Ctrl-C in a terminal, checked by hand, works). Without a network namespace: cannot_run (fails under CI, skipped elsewhere).
set -u
top=$1 build=$2
. "$(dirname "$0")/../support/cannot_run.sh"
if ! unshare -rn true 2>/dev/null && ! { [ "$(id -u)" -eq 0 ] && unshare -n true 2>/dev/null; }; then
  cannot_run "no network namespace can be made here (unshare -rn / unshare -n)"
fi
tmp=$(mktemp -d)
out=$tmp/live
cli=$build/daemon/cli/spancal
S=$out/control.sock
# A failure stops what try-live started too (SIGTERM, as a pass does): nothing is left running.
fail() {
  echo "FAIL: $*"; echo "--- try-live output"; cat "$tmp/try-live.log"
  for f in "$out"/*.log; do echo "--- $f"; tail -20 "$f"; done
  [ -n "${pid:-}" ] && kill -TERM "$pid" 2>/dev/null
  for _ in $(seq 300); do kill -0 "${pid:-0}" 2>/dev/null || break; sleep 0.1; done
  exit 1
}
"$top/tools/try-live.sh" --out "$out" --build "$build" >"$tmp/try-live.log" 2>&1 &
pid=$!
for _ in $(seq 1200); do grep -q "Ctrl-C here" "$tmp/try-live.log" && break; kill -0 $pid 2>/dev/null || break; sleep 0.1; done
grep -q "Ctrl-C here" "$tmp/try-live.log" || fail "try-live did not say it is running"
for cmd in "spancal watch --socket" "spancal start --socket" "spancal confirm --socket" \
  "spancal commit --socket" "spancal check --socket"; do
  grep -q -- "$cmd" "$tmp/try-live.log" || fail "try-live does not print '$cmd'"
done
phase() { "$cli" status --json --socket "$S" | grep -o '"phase":"[a-z-]*"' | head -1 | cut -d'"' -f4; }
# Confirms every prompt of the session in progress until it reaches phase $1.
run_to() {
  for _ in $(seq 300); do
    p=$(phase)
    [ "$p" = "$1" ] && return 0
    if [ "$p" = waiting-confirm ]; then
      sleep 0.5 # the fake rig places the target within 0.1 s of the prompt
      "$cli" confirm --socket "$S" >/dev/null 2>&1
    fi
    sleep 0.3
  done
  return 1
}
"$cli" watch --heartbeat 0 --socket "$S" >"$tmp/watch.txt" 2>&1 &
watcher=$!
sleep 0.3
"$cli" start --socket "$S" >/dev/null || fail "spancal start refused"
run_to awaiting-commit || fail "the session did not reach awaiting-commit: $(phase)"
"$cli" commit --socket "$S" >/dev/null || fail "spancal commit refused"
run_to idle || fail "the commit did not end the session"
wait $watcher
grep -q "ended: committed (revision 1)" "$tmp/watch.txt" || fail "watch: $(cat "$tmp/watch.txt")"
"$cli" status --socket "$S" | grep -q "committed: revision 1" || fail "status after the commit"
"$cli" check --socket "$S" >/dev/null || fail "spancal check refused"
run_to idle || fail "the check session did not end"
"$cli" status --socket "$S" | grep -q "last check: holds" || fail "check: $("$cli" status --socket "$S")"
"$cli" history --socket "$S" | grep -q "^revision 1  committed 20" || fail "history: $("$cli" history --socket "$S")"
kill -TERM $pid
for _ in $(seq 300); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
kill -0 $pid 2>/dev/null && fail "try-live still running 30 s after SIGTERM"
pgrep -f -- "$out/spancald.toml" >/dev/null && fail "a spancald on $out is still running"
pgrep -f -- "spancal-fake-rig --out $out" >/dev/null && fail "the fake rig is still running"
[ -e "$S" ] && fail "the control socket was left behind"
echo "ok   try-live: a session committed revision 1, a check held, everything stopped on SIGTERM"
rm -rf "$tmp"
