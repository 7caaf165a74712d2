# Sourced by the shell tests: the shell form of cannot_run.hpp. A check that cannot run here
# fails under CI (CI set, and not "false" or "0": .ci/run sets CI=true), naming what is
# missing; elsewhere it exits 77, which CTest reports as Skipped (SKIP_RETURN_CODE 77), and
# tools/test.sh lists it with this reason.
cannot_run() {
  case "${CI:-}" in
    "" | false | 0)
      echo "NOT RUN: $1 (with CI=true this test fails)"
      exit 77
      ;;
    *)
      echo "FAIL: CANNOT RUN (CI is set, so this is a failure): $1"
      exit 1
      ;;
  esac
}
