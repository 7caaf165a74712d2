#!/bin/sh
# expect_cannot_run.sh NO_NAMESPACES TEST_PROGRAM SUITE.TEST
# Runs one network-namespace test under no_namespaces (tests/acquire/no_namespaces.cpp: no
# namespace can be made, as in a container under a default seccomp profile) and checks what
# cannot_run.hpp promises:
#   with CI=true:  the test FAILS, saying it cannot run and why (unshare refused, EPERM);
#   without CI:    the test is skipped, saying NOT RUN and why, and the program exits 0.
set -u
wrap=$1 prog=$2 test=$3
fail=0
has() { case "$1" in *"$2"*) return 0 ;; esac; return 1; }

ci=$(CI=true "$wrap" "$prog" --gtest_filter="$test" 2>&1)
ci_rc=$?
[ "$ci_rc" -ne 0 ] || { echo "FAIL: with CI=true and no namespaces, $test passed (exit 0)"; fail=1; }
for want in "CANNOT RUN (CI is set" "unshare(CLONE_NEWNET): Operation not permitted" \
            "[  FAILED  ] $test"; do
  has "$ci" "$want" || { echo "FAIL: with CI=true: no '$want' in the output"; fail=1; }
done

plain=$(env -u CI "$wrap" "$prog" --gtest_filter="$test" 2>&1)
plain_rc=$?
[ "$plain_rc" -eq 0 ] || { echo "FAIL: without CI, $test exited $plain_rc (expected a skip)"; fail=1; }
for want in "NOT RUN: cannot create a network namespace" "[  SKIPPED ] $test"; do
  has "$plain" "$want" || { echo "FAIL: without CI: no '$want' in the output"; fail=1; }
done

if [ "$fail" -ne 0 ]; then
  printf '%s\n' "--- with CI=true (exit $ci_rc):" "$ci" "--- without CI (exit $plain_rc):" "$plain"
  exit 1
fi
echo "ok: with CI=true $test failed naming the refused unshare (exit $ci_rc); without CI it was skipped saying so"
