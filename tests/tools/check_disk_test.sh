#!/bin/sh
# tools/check-disk.sh on small file systems (tmpfs of a set size; root only): refuses below
# its need with a message naming the folder, passes above it. Not root: cannot_run (fails
# under CI, skipped elsewhere).
set -u
check=$1
. "$(dirname "$0")/../support/cannot_run.sh"
[ "$(id -u)" -eq 0 ] || cannot_run "needs root to mount a tmpfs of a set size; run as root"
dir=$(mktemp -d)
trap 'umount "$dir" 2>/dev/null; rmdir "$dir"' EXIT
fail=0
# expect SIZE CONFIGURED WANT_RC
expect() {
  umount "$dir" 2>/dev/null
  mount -t tmpfs -o "size=$1" tmpfs "$dir" || cannot_run "root, but mount -t tmpfs failed (no CAP_SYS_ADMIN?)"
  if [ "$2" = yes ]; then
    mkdir -p "$dir/b" && touch "$dir/b/CMakeCache.txt"
    out=$("$check" "$dir/b" 2>&1)
  else
    out=$("$check" "$dir/b/new" 2>&1) # a folder still to be made
  fi
  rc=$?
  if [ "$rc" -ne "$3" ]; then
    echo "FAIL: $1 configured=$2: exit $rc, expected $3: $out"; fail=1
  elif [ "$3" -ne 0 ] && ! echo "$out" | grep -q "MB free on the file system of $dir/b"; then
    echo "FAIL: $1 configured=$2: the message does not name the folder: $out"; fail=1
  else
    echo "ok   $1 configured=$2: exit $rc ${out:+($out)}"
  fi
}
expect 10m no 1
expect 2g no 1
expect 4g no 0
expect 512m yes 1
expect 2g yes 0
exit $fail
