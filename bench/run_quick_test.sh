#!/usr/bin/env bash
# CI smoke test of bench/run (ctest bench/run_quick): runs `bench/run BUILD_DIR --quick` (a
# few seconds) and checks that it exits 0 and prints one well-formed table: the header, a
# row per quick case in order (and the derived rows), numbers where numbers belong, the
# capped case as "did not finish in 1 s (reached t = T)", met yes/no exactly where there is a
# target. Timings are never asserted (only their form). Also: bad options exit 64 at once.
#   bench/run_quick_test.sh BUILD_DIR
set -uo pipefail
BUILD="${1:?usage: bench/run_quick_test.sh BUILD_DIR}"
RUN="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/run"
fail() { echo "FAIL: $*" >&2; exit 1; }

for bad in "--cases bogus" "--cases chain_1" "--cases fleet_7:10" "--repeat 0" "--cap x" "--nope"; do
  # shellcheck disable=SC2086
  "$RUN" "$BUILD" $bad >/dev/null 2>&1; rc=$?
  [ $rc = 64 ] || fail "bench/run $bad: exit $rc, expected 64"
done

out="$("$RUN" "$BUILD" --quick)"; rc=$?
printf '%s\n' "$out"
[ $rc = 0 ] || fail "bench/run --quick exited $rc"

printf '%s\n' "$out" | awk '
  function fail(msg) { print "FAIL: " msg " (line " NR ": " $0 ")" > "/dev/stderr"; bad = 1; exit 1 }
  function trim(s) { gsub(/^ +| +$/, "", s); return s }
  function num(s) { return s ~ /^[0-9]+(\.[0-9]+)?$/ }
  BEGIN {
    header = "| case | unknowns | rounds | hcc wall [s] | hand wall [s] | hcc CPU [s] | hand CPU [s] | hcc peak RSS [MB] | hand peak RSS [MB] | IDA steps hcc / hand | measured | target | met |"
    n = split("robertson bouncing_ball chain_10 chain_100 fleet_1:2 fleet_1:20 fleet_10:2 fleet_1:100000:1 setup_growth", want, " ")
    want[++n] = "fleet_10:2 / fleet_1:2"; want[++n] = "fleet_1 memory, 2 s → 20 s"
    state = 0   # 0 before the table, 1 in it, 2 after it
  }
  /^\|/ {
    if (state == 2) fail("a second table")
    if (state == 0) { if ($0 != header) fail("header"); state = 1; next }
    if (k == 0 && !sep) { if ($0 != "|---|---|---|---|---|---|---|---|---|---|---|---|---|") fail("separator"); sep = 1; next }
    m = split($0, f, "|")
    if (m != 15 || f[1] != "" || f[15] != "") fail("a row with " m - 2 " cells, not 13")
    for (i = 2; i <= 14; i++) c[i - 1] = trim(f[i])
    k++
    if (c[1] != want[k]) fail("row " k " is \"" c[1] "\", expected \"" want[k] "\"")
    if (c[12] == "—") { if (c[13] != "—") fail("met without a target") }
    else if (c[13] != "yes" && c[13] != "no") fail("met is \"" c[13] "\"")
    if (k <= 4) {   # paired: both programs, numbers, the ratio
      for (i = 4; i <= 9; i++) if (!num(c[i])) fail("column " i " not a number")
      if (c[3] != "1" || c[2] !~ /^[0-9]+$/) fail("rounds or unknowns")
      if (c[10] !~ /^[0-9]+ \/ [0-9]+$/) fail("IDA steps")
      if (c[11] !~ /^[0-9.]+x \(CPU\), [0-9.]+x \(wall\)$/) fail("measured ratio")
    } else if (k <= 7) {   # finished fleet runs
      if (!num(c[4]) || !num(c[6]) || !num(c[8]) || c[5] != "—") fail("fleet columns")
      if (c[10] !~ /^[0-9]+ \/ —$/) fail("fleet IDA steps")
      if (c[11] !~ /^[0-9]+x real time \(CPU\), [0-9]+x \(wall\)$/) fail("real-time factor")
    } else if (k == 8) {   # stopped by its cap
      if (c[4] != "> 1") fail("capped wall column")
      if (c[11] !~ /^did not finish in 1 s \(reached t = [0-9.e+-]+\)$/) fail("capped case")
      if (c[12] != "≥ 2000x") fail("one-rover target")
    } else if (k == 9) {
      if (c[2] != "1000–3000" || !num(c[4]) || !num(c[6]) || !num(c[8])) fail("setup_growth columns")
      if (c[11] !~ /^exponent [0-9.]+ \(CPU; wall [0-9.]+\)$/ || c[12] != "≤ 1.1") fail("setup_growth exponent")
    } else if (k == 10) {
      if (c[11] !~ /^[0-9.]+x \(CPU\), [0-9.]+x \(wall\)$/ || c[12] != "≤ 15x") fail("fleet ratio")
    } else if (k == 11) {
      if (c[8] !~ /^[0-9.]+ → [0-9.]+$/ || c[12] !~ /^≤ [0-9.]+ MB/) fail("fleet memory")
    }
    next
  }
  { if (state == 1) state = 2 }
  END { if (bad) exit 1
        if (state == 0) { print "FAIL: no table" > "/dev/stderr"; exit 1 }
        if (k != n) { print "FAIL: " k " rows, expected " n > "/dev/stderr"; exit 1 } }
' || fail "the table is not well formed"
echo "bench/run --quick: the table is well formed"
