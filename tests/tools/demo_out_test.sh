#!/usr/bin/env bash
# tools/demo.sh --out DIR empties DIR first: it must refuse a folder that holds files no demo
# wrote (`--out ~` would otherwise delete a home directory) and a path that is not a folder,
# keeping what is there, before it builds anything.
set -u
demo=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
mkdir "$tmp/mine" && echo precious >"$tmp/mine/thesis.tex"
out=$(SPANCAL_BUILD_DIR=$tmp/no-build bash "$demo" --out "$tmp/mine" 2>&1)
rc=$?
[ "$rc" -eq 2 ] || { echo "folder with foreign files: exit $rc, want 2"; fail=1; }
grep -q "no demo wrote" <<<"$out" || { echo "no reason given: $out"; fail=1; }
grep -q "^FAIL: " <<<"$out" || { echo "no FAIL line: $out"; fail=1; }
[ "$(cat "$tmp/mine/thesis.tex" 2>/dev/null)" = precious ] || { echo "the file was lost"; fail=1; }
echo data >"$tmp/file"
out=$(SPANCAL_BUILD_DIR=$tmp/no-build bash "$demo" --out "$tmp/file" 2>&1)
rc=$?
[ "$rc" -eq 2 ] || { echo "a file as --out: exit $rc, want 2"; fail=1; }
[ "$(cat "$tmp/file")" = data ] || { echo "the file named by --out was lost"; fail=1; }
[ -d "$tmp/no-build" ] && { echo "it built before refusing"; fail=1; }
[ "$fail" -eq 0 ] && echo "PASS: demo.sh refuses a foreign folder and a file as --out, keeping both"
exit "$fail"
