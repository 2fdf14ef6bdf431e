#!/usr/bin/env bash
# Runs a command and checks both its exit status and its output (stdout+stderr).
#
#   run-expect.sh --pass REGEX [REGEX...] -- COMMAND [ARG...]   exit 0 and every REGEX matches
#   run-expect.sh --fail REGEX [REGEX...] -- COMMAND [ARG...]   exit non-zero (not a timeout)
#                                                                and every REGEX matches
#
# ctest's PASS_REGULAR_EXPRESSION ignores the exit status and WILL_FAIL ignores the output;
# the bare-metal tests need both. REGEX is an extended regular expression (grep -E).
set -u
usage() {
  echo "usage: $0 --pass|--fail REGEX [REGEX...] -- COMMAND [ARG...]" >&2
  exit 2
}
[ $# -ge 1 ] || usage
mode=$1
shift
case "$mode" in --pass | --fail) ;; *) usage ;; esac
patterns=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  patterns+=("$1")
  shift
done
[ $# -ge 2 ] && [ ${#patterns[@]} -gt 0 ] || usage
shift
out=$("$@" 2>&1)
rc=$?
printf '%s\n' "$out"
if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
  echo "run-expect: FAIL: the command timed out (exit $rc)" >&2
  exit 1
fi
if [ "$mode" = --pass ] && [ $rc -ne 0 ]; then
  echo "run-expect: FAIL: the command exited $rc, expected 0" >&2
  exit 1
fi
if [ "$mode" = --fail ] && [ $rc -eq 0 ]; then
  echo "run-expect: FAIL: the command exited 0, expected a failure" >&2
  exit 1
fi
for p in "${patterns[@]}"; do
  if ! printf '%s\n' "$out" | grep -Eq -- "$p"; then
    echo "run-expect: FAIL: exit $rc, but the output does not match /$p/" >&2
    exit 1
  fi
done
echo "run-expect: OK: exit $rc, output matches: ${patterns[*]}"
exit 0
