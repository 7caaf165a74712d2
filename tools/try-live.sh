#!/usr/bin/env bash
# Try the appliance live, in one command: the real spancald (as systemd would run it, but
# with everything under one folder) on three GigE Vision fake cameras, each on its own
# 127.0.0.x inside a network namespace this script makes (a user namespace when not root), the
# operator panel through the pipe GPIO backend. The fake rig (spancal-fake-rig) renders a known
# rig and puts the target wherever the service's prompt asks, so you only drive the client:
# start, confirm, watch, commit, check. Ctrl-C (or SIGTERM) stops the service and the cameras.
#
#   tools/try-live.sh [--out DIR] [--build DIR]
# Builds only spancald, spancal and spancal-fake-rig (in --build, default build/).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

if [[ "${1:-}" == --inside ]]; then
  # In the namespace: addresses, the cameras, the service; stop both when told or when one ends.
  out=$2 build=$3
  ip link set lo up
  for i in 2 3 4; do ip addr add "127.0.0.$i/8" dev lo; done
  # Each in a session of its own, so that a Ctrl-C reaches only the scripts, which stop the
  # service first and the cameras after it (cameras gone first make its stop wait for their
  # heartbeats).
  setsid "$build/daemon/spancald/spancal-fake-rig" --out "$out" >"$out/fake-rig.log" 2>&1 &
  rig=$!
  daemon=
  stop() {
    trap "" TERM INT HUP # a second signal must not cut the clean-up short
    trap - EXIT
    [[ -n "$daemon" ]] && kill -TERM "$daemon" 2>/dev/null && wait "$daemon" 2>/dev/null
    kill -TERM "$rig" 2>/dev/null && wait "$rig" 2>/dev/null
    exit 0
  }
  trap stop EXIT TERM INT HUP
  for _ in $(seq 600); do [[ -e "$out/ready" ]] && break; kill -0 "$rig" 2>/dev/null || break; sleep 0.1; done
  if [[ ! -e "$out/ready" ]]; then
    echo "try-live: the fake cameras did not start:" >&2
    cat "$out/fake-rig.log" >&2
    exit 1
  fi
  mkfifo "$out/gpio.fifo"
  setsid "$build/daemon/spancald/spancald" --config "$out/spancald.toml" --gpio-fifo "$out/gpio.fifo" \
    >"$out/spancald.log" 2>&1 &
  daemon=$!
  wait -n "$rig" "$daemon" || true
  echo "try-live: $( kill -0 "$daemon" 2>/dev/null && echo the fake rig || echo spancald) ended; see $out/*.log" >&2
  exit 1
fi

out= build=${SPANCAL_BUILD_DIR:-$top/build}
while [[ $# -gt 0 ]]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    -h | --help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "try-live: unknown argument '$1' (--out DIR, --build DIR)" >&2; exit 2 ;;
  esac
done
out=${out:-$(mktemp -d /tmp/spancal-live.XXXXXX)}
mkdir -p "$out"
out=$(cd "$out" && pwd)
if [[ -n "$(ls -A "$out")" ]]; then
  echo "try-live: $out is not empty (give an empty or new --out)" >&2
  exit 2
fi
command -v ip >/dev/null || { echo "try-live: needs ip (Debian package iproute2)" >&2; exit 1; }

build=$(mkdir -p "$build" && cd "$build" && pwd)
echo "try-live: building spancald, spancal, spancal-fake-rig in $build (log: $out/build.log)"
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >"$out/build.log" 2>&1 ||
    { tail -30 "$out/build.log"; exit 1; }
fi
cmake --build "$build" -j"$(nproc)" --target spancald spancal spancal-fake-rig >>"$out/build.log" 2>&1 ||
  { tail -30 "$out/build.log"; echo "try-live: the build failed" >&2; exit 1; }

# A network namespace of its own: as root directly, otherwise inside a user namespace (as
# tests/acquire/netns.hpp does). Never the host's interfaces.
if [[ $(id -u) -eq 0 ]] && unshare -n true 2>/dev/null; then
  ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then
  ns=(unshare -rn)
else
  echo "try-live: cannot make a network namespace (unshare -n as root, or unshare -rn with user" \
    "namespaces: sysctl kernel.unprivileged_userns_clone=1); the fake cameras need their own" \
    "127.0.0.x" >&2
  exit 1
fi
"${ns[@]}" bash "$0" --inside "$out" "$build" &
inner=$!
finish() {
  trap "" INT TERM HUP
  trap - EXIT
  kill -TERM "$inner" 2>/dev/null || true
  wait "$inner" 2>/dev/null || true
  echo "try-live: stopped (everything it wrote is in $out)"
}
trap finish EXIT INT TERM HUP

cli=$build/daemon/cli/spancal
sock=$out/control.sock
for _ in $(seq 900); do
  "$cli" status --socket "$sock" >/dev/null 2>&1 && break
  kill -0 "$inner" 2>/dev/null || { echo "try-live: it did not start; see $out/*.log" >&2; exit 1; }
  sleep 0.1
done
"$cli" status --socket "$sock" >/dev/null 2>&1 || { echo "try-live: no answer on $sock" >&2; exit 1; }
cat <<EOF

spancald is running: 3 GigE Vision fake cameras (127.0.0.2..4 in a network namespace), the
operator panel on the pipe GPIO backend, everything under $out
(spancald.toml, spancald.log, extrinsics/, sessions/). The fake rig puts the target where each
prompt asks; you play the operator. In another terminal:

  alias spancal='$cli'; export S=$sock
  spancal watch --socket \$S      # follow a session: one line per event
  spancal start --socket \$S      # a calibration session (3 placements)
  spancal confirm --socket \$S    # the foot switch: take the shot (repeat per prompt)
  spancal status --socket \$S     # where it is, the next instruction, the lamp
  spancal commit --socket \$S     # make the solved calibration the one in force
  spancal check --socket \$S      # has the rig moved? (one placement, then confirm)
  spancal history --socket \$S
The panel's buttons, as a wire would press them:
  echo start 1 > $out/gpio.fifo; sleep 0.1; echo start 0 > $out/gpio.fifo

Ctrl-C here stops spancald and the cameras.
EOF
wait "$inner" || true
