#!/usr/bin/env bash
# The whole test suite: install what is missing, build, run every test with CTest, then list
# the tests that did not run, with their reasons.
#   tools/test.sh [--sanitize] [CTEST ARGS...]
# Under CI (the CI variable set and not "false" or "0"; .ci/run sets CI=true) a test that
# cannot run here fails (tests/support/cannot_run.hpp), and a skipped test fails the run too:
# a green CI run means every test ran.
# --sanitize: the suite built with ASan + UBSan (SPANCAL_SANITIZE) in its own tree,
# build-sanitize/, and run with every sanitizer stopping at its first error
# (docs/reliability.md "Sanitizers": how long it takes and how often it is run).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ "${1:-}" = --sanitize ]; then
  shift
  export SPANCAL_BUILD_DIR=${SPANCAL_BUILD_DIR:-$top/build-sanitize}
  # The benchmarks are not tests; building them under ASan would only cost time.
  export SPANCAL_CMAKE_ARGS="${SPANCAL_CMAKE_ARGS:-} -DSPANCAL_SANITIZE=ON -DSPANCAL_BUILD_BENCH=OFF"
  export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1
  export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
fi
"$top/tools/bootstrap.sh"
build=${SPANCAL_BUILD_DIR:-$top/build}
cd "$build"
junit=$build/ctest-junit.xml
rm -f "$junit"
rc=0
ctest --output-on-failure -j "$(nproc)" --output-junit "$junit" "$@" || rc=$?

# The tests CTest did not run (skipped: GTEST_SKIP, exit 77), each with the first NOT RUN line
# of its output (cannot_run.hpp/.sh print one).
skipped=0
if [ -f "$junit" ]; then
  report=$(awk '
    /<testcase / { name = $0; sub(/.*<testcase name="/, "", name); sub(/".*/, "", name)
                   notrun = ($0 ~ /status="(notrun|disabled)"/); why = "" }
    notrun && why == "" && /NOT RUN: / { why = $0; sub(/.*NOT RUN: /, "", why) }
    /<\/testcase>/ && notrun { print "  " name ": " (why == "" ? "(no reason given)" : why)
                               notrun = 0 }
  ' "$junit" | sed 's/&quot;/"/g; s/&apos;/'"'"'/g; s/&lt;/</g; s/&gt;/>/g; s/&amp;/\&/g')
  [ -z "$report" ] || skipped=$(printf '%s\n' "$report" | wc -l)
  echo
  echo "spancal: $skipped test(s) skipped (not run)"
  [ -z "$report" ] || printf '%s\n' "$report"
else
  echo "spancal: no CTest report ($junit); cannot count the skipped tests" >&2
  rc=1
fi
case "${CI:-}" in
  "" | false | 0) ;;
  *)
    if [ "$skipped" -ne 0 ]; then
      echo "spancal: CI is set and $skipped test(s) did not run: the run fails" >&2
      rc=1
    fi
    ;;
esac
exit "$rc"
