#!/usr/bin/env bash
# Tests of the `hcc` command line as a user meets it: exit codes, messages, the files it
# writes and refuses to write, signals. Usage: cli_tests.sh HCC CASE (ctest runs one case
# per test; tests/cli/CMakeLists.txt lists the `case_*` functions below). Needs only bash
# and coreutils (no python). Every case runs in a fresh temporary folder.
set -u

HCC=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
CASE=$2
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1

fail() {
  echo "FAIL ($CASE): $*"
  for f in out.txt err.txt; do
    [ -f "$f" ] && { echo "--- $f"; head -c 2000 "$f"; }
  done
  exit 1
}

# run WANT_EXIT hcc-args...: runs hcc with stdout in out.txt, stderr in err.txt.
run() {
  local want=$1
  shift
  "$HCC" "$@" >out.txt 2>err.txt
  local got=$?
  [ "$got" -eq "$want" ] || fail "hcc $* exited $got, expected $want"
}

# err_has TEXT: stderr of the last run contains TEXT (a fixed string).
err_has() { grep -qF -- "$1" err.txt || fail "stderr lacks '$1'"; }

# whole_rows FILE: every line has as many fields as the header (no torn row), and the
# file ends with a newline.
whole_rows() {
  [ -s "$1" ] || fail "$1 is empty"
  [ "$(tail -c 1 "$1" | od -An -c | tr -d ' ')" = '\n' ] || fail "$1 does not end in a newline"
  local bad
  bad=$(awk -F, 'NR == 1 { n = NF } NF != n { print NR ": " $0; exit }' "$1")
  [ -z "$bad" ] || fail "$1: a row with the wrong number of fields: $bad"
}

ball() {
  cat >ball.hcc <<'M'
class Ball(h0 = 1.0, e = 0.7, g = 9.81) {
  var y = h0, v = 0;
  always { y' = v, v' = -g },
  always if (y = 0 && prev(v) < 0) then v = -e * prev(v)
}
Ball b;
M
}

# A model that runs until it is stopped: rows every --dt, for as long as --until says.
long_model() {
  cat >long.hcc <<'M'
var x = 0;
always x' = 1
M
}

# --- 1. --max-errors must be at least 1 (0 used to switch the checker off: a crash).
case_max_errors_range() {
  echo 'class A(p) { var v; } A a;' >a.hcc
  for v in 0 -1 100001 2.5 0x10; do
    run 64 run a.hcc --until 1 --out x.csv --max-errors "$v"
    err_has "--max-errors"
    run 64 check a.hcc --max-errors "$v"
  done
  [ ! -e x.csv ] || fail "x.csv written although the command line was rejected"
  run 65 run a.hcc --until 1 --out x.csv --max-errors 1
}

# --- 2. write failures are errors (exit 74) that say what and why.
case_write_dev_full() {
  ball
  run 74 run ball.hcc --until 1 --out /dev/full
  err_has "cannot write '/dev/full': No space left on device"
  run 74 run ball.hcc --until 1 --out x.csv --events /dev/full
  err_has "cannot write '/dev/full': No space left on device"
}

case_write_closed_stdout() {
  ball
  "$HCC" run ball.hcc --until 1 --out - >&- 2>err.txt
  local got=$?
  [ $got -eq 74 ] || fail "closed stdout: exit $got, expected 74"
  err_has "cannot write standard output: Bad file descriptor"
  # The CSV on a file and a closed stdout: the file must not become standard output.
  printf 'var x = 0;\nalways x'"'"' = 1,\nprint("hello")\n' >p.hcc
  "$HCC" run p.hcc --until 1 --out p.csv >&- 2>err.txt
  got=$?
  [ $got -eq 74 ] || fail "print to a closed stdout: exit $got, expected 74"
  grep -q hello p.csv && fail "print output landed in the CSV"
  whole_rows p.csv
}

case_write_broken_pipe() {
  long_model
  "$HCC" run long.hcc --until 1e6 --dt 1e-3 --max-rows 1e9 --out - 2>err.txt | head -n 3 >out.txt
  local got=${PIPESTATUS[0]}
  [ "$got" -eq 74 ] || fail "a closed pipe: exit $got, expected 74"
  err_has "cannot write standard output: Broken pipe"
}

# A full file system, simulated by a file size limit (write() fails with EFBIG after a
# partial write): the rows written before stay, whole.
case_write_file_too_large() {
  long_model
  (
    trap '' XFSZ
    ulimit -f 8 # 8 KiB
    exec "$HCC" run long.hcc --until 100 --dt 1e-3 --out big.csv 2>err.txt
  )
  local got=$?
  [ $got -eq 74 ] || fail "file size limit: exit $got, expected 74"
  err_has "cannot write 'big.csv': File too large"
  whole_rows big.csv
  [ "$(wc -l <big.csv)" -gt 100 ] || fail "the rows written before the failure are gone"
  # The events log too (one event per wait, many of them).
  printf 'var c = 0;\ndiscrete int n = 0;\nalways c'"'"' = 1,\nalways if (prev(c) >= 0.001) then { c = 0, n = prev(n) + 1 }\n' >ev.hcc
  rm -f big.csv
  (
    trap '' XFSZ
    ulimit -f 8
    exec "$HCC" run ev.hcc --until 100 --dt 10 --out /dev/null --events big.csv 2>err.txt
  )
  got=$?
  [ $got -eq 74 ] || fail "file size limit on the events log: exit $got, expected 74"
  err_has "cannot write 'big.csv': File too large"
  whole_rows big.csv
}

# --- 3. signals: the CSV ends in a whole row, the message says when, exit 128 + N.
# Waits until `csv` has `want` lines (at most 20 s: a sanitizer build starts slowly).
wait_rows() {
  local csv=$1 want=$2 n=0
  while [ "$(wc -l 2>/dev/null <"$csv" || echo 0)" -lt "$want" ] && [ $n -lt 200 ]; do
    sleep 0.1
    n=$((n + 1))
  done
}

# Waits up to `tenths` tenths of a second for `pid` to exit (else kills it and fails with
# `what`); returns its exit status.
wait_exit() {
  local pid=$1 tenths=$2 what=$3 i=0
  while kill -0 "$pid" 2>/dev/null && [ $i -lt "$tenths" ]; do
    sleep 0.1
    i=$((i + 1))
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -s KILL "$pid"
    fail "$what"
  fi
  wait "$pid"
}

interrupt_with() {
  local sig=$1 want=$2
  long_model
  rm -f long.csv
  "$HCC" run long.hcc --until 1e6 --dt 1e-3 --max-rows 1e9 --out long.csv 2>err.txt &
  local pid=$!
  wait_rows long.csv 20  # signal once rows are coming
  kill -s "$sig" $pid
  wait_exit $pid 100 "hcc still running 10 s after SIG$sig"
  local got=$?
  [ $got -eq "$want" ] || fail "SIG$sig: exit $got, expected $want"
  err_has "interrupted at t = "
  err_has "(SIG$sig)"
  whole_rows long.csv
  [ "$(wc -l <long.csv)" -gt 10 ] || fail "SIG$sig: rows missing"
  # The message's time is the last row's.
  local last t
  last=$(tail -n 1 long.csv | cut -d, -f1)
  t=$(sed -n 's/.*interrupted at t = \([^ ]*\) .*/\1/p' err.txt)
  [ "$last" = "$t" ] || fail "message says t = $t, the last row is at $last"
}
case_signal_int() { interrupt_with INT 130; }
case_signal_term() { interrupt_with TERM 143; }
case_signal_hup() { interrupt_with HUP 129; }

# A signal during one long piece of work, not between rows: the engine polls the flag
# inside it (EngineOptions::interrupt_signal). SIGTERM once the first row is out and about
# a second has passed; hcc must exit with 143 within a few seconds, whole rows only.
interrupt_long() {
  local model=$1 csv=$2
  shift 2
  rm -f "$csv"
  "$HCC" run "$model" "$@" --out "$csv" 2>err.txt &
  local pid=$!
  wait_rows "$csv" 2
  sleep 1
  kill -0 $pid 2>/dev/null || fail "$model: the run ended before the signal (too short a test)"
  kill -s TERM $pid
  wait_exit $pid 50 "$model: hcc still running 5 s after SIGTERM"
  local got=$?
  [ $got -eq 143 ] || fail "$model: exit $got, expected 143"
  err_has "(SIGTERM)"
  whole_rows "$csv"
}

# One instant that takes minutes: at t = 0.5, 1500 asks whose bodies each tell an element
# of one array (judging each guard walks every pending body). The CSV ends with the
# instant's left-limit row, t = 0.5, x = 0.5.
case_signal_term_long_instant() {
  cat >inst.hcc <<'M'
var x = 0, b[1500];
always x' = 1,
wait 0.5 do forall i in 0..1499 do if x > 0 then b[i] = i
M
  interrupt_long inst.hcc inst.csv --until 1 --dt 0.1 --record x
  err_has "interrupted at t = 0.5 "
  local last
  last=$(tail -n 1 inst.csv)
  awk -F, '{ d = $2 - 0.5; if (d < 0) d = -d; exit !($1 == 0.5 && d < 1e-9) }' <<<"$last" ||
    fail "last row '$last', expected the left limit at t = 0.5"
}

# One interval step of output that takes seconds: 300 fast oscillators at rtol 1e-10 (some
# 20000 IDA steps per second of model time) and one output step of 1000 s. Only the t = 0 row
# is whole when the signal comes.
case_signal_term_long_interval() {
  cat >osc.hcc <<'M'
var x = 0, p[300], q[300];
forall i in 0..299 do { p[i] = 0, q[i] = 1 },
always x' = 1,
always forall i in 0..299 do { p[i]' = 1e3 * q[i], q[i]' = -1e3 * p[i] }
M
  # One output step of 1000 s: minutes of work even on a fast machine, so the signal comes
  # inside it however fast the build is.
  interrupt_long osc.hcc osc.csv --until 1000 --dt 1000 --rtol 1e-10 --record x
  err_has "interrupted at t = 0 "
  [ "$(cat osc.csv)" = "$(printf 'time,x\n0,0')" ] || fail "osc.csv: $(cat osc.csv)"
}

# Rows reach the file while the run goes on (not only when a buffer fills or at the end):
# the rows up to t = 1 are on disk although the run is still busy after that (at t = 1,
# 600 oscillators start and each output step then takes many expensive IDA steps).
case_rows_promptly() {
  cat >slow.hcc <<'M'
var x = 0, p[300], q[300];
discrete real w = 0;
forall i in 0..299 do { p[i] = 0, q[i] = 1 },
always x' = 1,
always forall i in 0..299 do { p[i]' = w * q[i], q[i]' = -w * p[i] },
wait 1 do w = 1e4
M
  "$HCC" run slow.hcc --until 1e6 --dt 0.01 --max-rows 1e9 --record x --out slow.csv 2>err.txt &
  local pid=$!
  # Poll (a sanitizer build is slow); a buffer that holds the rows never gets there.
  local lines=0 i=0
  while [ $i -lt 100 ]; do
    sleep 0.2
    lines=$(wc -l 2>/dev/null <slow.csv || echo 0)
    [ "$lines" -ge 101 ] && break
    i=$((i + 1))
  done
  kill -s KILL $pid
  wait $pid 2>/dev/null
  [ "$lines" -ge 101 ] || fail "only $lines lines on disk 20 s into the run (want the 100 rows up to t = 1)"
}

# --- 4. outputs never destroy inputs.
case_never_overwrite_inputs() {
  ball
  cp ball.hcc model.csv
  cp ball.hcc keep.hcc
  # The default output name of model.csv is model.csv itself.
  run 64 run model.csv --until 1
  err_has "refusing"
  cmp -s model.csv keep.hcc || fail "model.csv was changed"
  run 64 run ball.hcc --until 1 --out ball.hcc
  cmp -s ball.hcc keep.hcc || fail "ball.hcc was changed by --out"
  run 64 run ball.hcc --until 1 --out ./ball.hcc
  run 64 run ball.hcc --until 1 --out x.csv --events ball.hcc
  cmp -s ball.hcc keep.hcc || fail "ball.hcc was changed by --events"
  [ ! -e x.csv ] || fail "x.csv created although the run was refused"
  ln -s ball.hcc link.csv
  run 64 run ball.hcc --until 1 --out link.csv
  ln ball.hcc hard.csv
  run 64 run ball.hcc --until 1 --out hard.csv
  cmp -s ball.hcc keep.hcc || fail "ball.hcc was changed through a link"
  # An imported file.
  mkdir lib
  printf 'class K(k = 1) { var z = k; }\n' >lib/k.hcc
  cp lib/k.hcc k.keep
  printf 'import "lib/k.hcc";\nK q;\n' >main.hcc
  run 64 run main.hcc --until 1 --out lib/k.hcc
  cmp -s lib/k.hcc k.keep || fail "the imported file was changed"
  # Standard output appended to the model.
  "$HCC" run ball.hcc --until 1 --out - >>ball.hcc 2>err.txt
  [ $? -eq 64 ] || fail "--out - >> model: not refused"
  cmp -s ball.hcc keep.hcc || fail "ball.hcc was changed through standard output"
  run 0 run ball.hcc --until 1 --out ok.csv
  whole_rows ok.csv
}

case_distinct_outputs() {
  ball
  run 64 run ball.hcc --until 1 --out same.csv --events same.csv
  run 64 run ball.hcc --until 1 --out same.csv --events ./same.csv
  echo old >same.csv
  ln same.csv other.csv
  run 64 run ball.hcc --until 1 --out same.csv --events other.csv
  [ "$(cat same.csv)" = old ] || fail "same.csv changed"
  run 64 run ball.hcc --until 1 --out - --events -
  # A bad --events path must not truncate --out first.
  echo keep >out.csv
  run 64 run ball.hcc --until 1 --out out.csv --events no/such/dir/ev.csv
  err_has "cannot write 'no/such/dir/ev.csv': No such file or directory"
  [ "$(cat out.csv)" = keep ] || fail "out.csv was truncated before the --events failure"
  rm -f new.csv
  run 64 run ball.hcc --until 1 --out new.csv --events no/such/dir/ev.csv
  [ ! -e new.csv ] || fail "new.csv left behind by a refused run"
}

# --- 5. every numeric option is validated (exit 64, the rule in the message).
case_validate_numbers() {
  ball
  local bad=(
    "--until inf" "--until nan" "--until 1e999" "--until 0" "--until -1" "--until 0x10"
    "--dt 1e-300" "--dt 0" "--dt -0.1" "--dt nan" "--dt inf"
    "--rtol -1" "--rtol nan" "--rtol 10" "--rtol 1e-20" "--rtol 0 --atol 0"
    "--atol -1" "--atol inf" "--zeno-points 0" "--zeno-points -3" "--zeno-window 0"
    "--zeno-window nan" "--zeno-window 5" "--max-rows 0" "--max-rows 1.5" "--max-rows 1e13"
    "--param b.h0=nan" "--param b.h0=inf" "--param b.h0=1e999" "--param b.h0=0x10"
    "--param b.h0=1e-999" "--param b.h0=" "--param b.h0=2x"
  )
  for args in "${bad[@]}"; do
    local opt=${args%% *}
    # shellcheck disable=SC2086
    if [[ $args == --until* ]]; then
      run 64 run ball.hcc --out x.csv $args
    else
      run 64 run ball.hcc --until 1 --out x.csv $args
    fi
    err_has "$opt"
    [ ! -e x.csv ] || fail "x.csv written for $args"
  done
  # The row cap: until/dt rows, raised by --max-rows.
  run 64 run ball.hcc --until 1 --dt 0.1 --max-rows 5 --out x.csv
  err_has "--max-rows"
  run 0 run ball.hcc --until 1 --dt 0.1 --max-rows 10 --out x.csv
  run 64 run ball.hcc --until 1 --max-rows 50 --out x.csv
  err_has "the default, until / 100"
  run 0 run ball.hcc --until 1 --dt 1e-4 --out x.csv
  run 0 run ball.hcc --until 1 --param b.h0=2.5e0 --rtol 0 --atol 1e-9 --out x.csv
  [ "$(sed -n 2p x.csv | cut -d, -f2)" = 2.5 ] || fail "--param b.h0=2.5e0 not applied"
  # plot's numbers
  run 0 run ball.hcc --until 1 --out p.csv
  for v in 0x200 1e3 abc 50; do
    run 64 plot p.csv --x time --y b.y --out p.svg --width "$v"
  done
  run 0 plot p.csv --x time --y b.y --out p.svg --width 300 --height 200
}

# --- 6. '-' is standard output for --events too.
case_events_dash() {
  ball
  run 0 run ball.hcc --until 1 --out x.csv --events -
  [ ! -e ./- ] || fail "a file named '-' was created"
  [ "$(head -n 1 out.txt)" = "time,cause,changed" ] || fail "the events log is not on stdout"
  grep -q '"root of ' out.txt || fail "no impact in the events log"
}

# --- 7. print lines go to stderr when the CSV is on stdout.
case_print_with_csv_on_stdout() {
  printf 'var x = 0;\nalways x'"'"' = 1,\nprint("hello", 42)\n' >p.hcc
  run 0 run p.hcc --until 1 --out -
  grep -q hello out.txt && fail "a print line inside the CSV on stdout"
  err_has "hello 42"
  whole_rows out.txt
  run 0 run p.hcc --until 1 --out x.csv
  grep -qx "hello 42" out.txt || fail "print output not on stdout when the CSV is a file"
  run 0 run p.hcc --until 1 --out x.csv --events -
  grep -q hello out.txt && fail "a print line inside the events log on stdout"
  err_has "hello 42"
}

# --- 8. the events log: no -0, changes visible.
case_events_values() {
  cat >ev.hcc <<'M'
discrete real a = 0.1122189109, b = 1, c = 0.5;
wait 1 do { a = prev(a) + 1e-15, b = -0.0 * prev(b), c = -prev(c) },
wait 2 do c = -0.0
M
  run 0 run ev.hcc --until 3 --out x.csv --events ev.csv
  grep -Eq '(^|[ ,;>"])-0([^.0-9]|$)' ev.csv && fail "'-0' in the events log: $(cat ev.csv)"
  grep -Eq '(^|[ ,;>"])-0([^.0-9]|$)' x.csv && fail "'-0' in the CSV: $(cat x.csv)"
  # Each listed change shows two different numbers.
  local same
  same=$(grep -oE '[a-z]+: [^ ;"]+ -> [^ ;"]+' ev.csv | awk '$2 == $4')
  [ -z "$same" ] || fail "a change that is no change: $same"
  # 0.1122189109 + 1e-15 in doubles, shortest form (Python's repr gives the same).
  grep -qF 'a: 0.1122189109 -> 0.112218910900001' ev.csv || fail "a's change not shown exactly: $(cat ev.csv)"
  grep -qF 'b: 1 -> 0' ev.csv || fail "b's change missing"
  grep -qF 'c: 0.5 -> -0.5' ev.csv || fail "c's change missing"
  # At t = 2, c goes from -0.5 to 0.
  grep -q '^2,' ev.csv || fail "no event at t = 2"
}

# --- 9. CSV numbers in shortest round-trip form.
case_csv_shortest() {
  printf 'var x = 0.1, y = 1e-7;\nalways { x'"'"' = 0, y'"'"' = 0 }\n' >c.hcc
  run 0 run c.hcc --until 0.3 --dt 0.03 --out c.csv
  [ "$(head -n 1 c.csv)" = "time,x,y" ] || fail "header: $(head -n 1 c.csv)"
  [ "$(sed -n 2p c.csv)" = "0,0.1,1e-07" ] || fail "row 1: $(sed -n 2p c.csv)"
  [ "$(sed -n 3p c.csv)" = "0.03,0.1,1e-07" ] || fail "row 2: $(sed -n 3p c.csv)"
  whole_rows c.csv
}

# --- a model read from standard input is a filter: the CSV goes to standard output (no file
# named "-.csv"), its print() lines to standard error.
case_stdin_model_is_a_filter() {
  printf 'var x = 0;\nalways x'"'"' = 1,\nwait 0.5 do print("half")\n' |
    "$HCC" run - --until 1 --dt 0.5 >out.txt 2>err.txt || fail "hcc run - failed"
  [ -e ./-.csv ] && fail "a file named -.csv was written"
  [ "$(head -n 1 out.txt)" = "time,x" ] || fail "no CSV on standard output"
  tail -n 1 out.txt | awk -F, '$1 == 1 && ($2 - 1 < 1e-9 && 1 - $2 < 1e-9) { ok = 1 } END { exit !ok }' ||
    fail "the last row is not x = t = 1"
  err_has "half"
  grep -q half out.txt && fail "print output landed in the CSV"
  return 0
}

# The README shows exactly what `hcc run examples/bouncing_ball.hcc ...` prints.
case_readme_example() {
  run 0 run "$ROOT/examples/bouncing_ball.hcc" --until 3 --out ball.csv
  awk '/^\$ head -3 ball.csv$/ { on = 1; next } on && /^```/ { exit } on { print }' \
    "$ROOT/README.md" >readme_head.txt
  [ "$(wc -l <readme_head.txt)" -eq 3 ] || fail "README: no 'head -3 ball.csv' block"
  head -n 3 ball.csv | cmp -s - readme_head.txt ||
    fail "README's head -3 differs from the output: $(head -n 3 ball.csv)"
  local first
  first=$(awk '/^\$ build\/release\/cli\/hcc run examples\/bouncing_ball.hcc/ { getline; print; exit }' \
    "$ROOT/README.md")
  [ "$(head -n 1 out.txt)" = "$first" ] || fail "README's first print line is '$first'"
  # Every line the run prints is in the README, in order.
  awk '/^\$ build\/release\/cli\/hcc run examples\/bouncing_ball.hcc/ { on = 1; next }
       on && /^\$/ { exit } on { print }' "$ROOT/README.md" >readme_out.txt
  cmp -s out.txt readme_out.txt || fail "README's printed lines differ from the run's"
  # The model shown is the example file itself (less its test expectations).
  awk '/^## A first model/ { s = 1 } s && /^```hcc$/ { on = 1; next } on && /^```$/ { exit }
       on { print }' "$ROOT/README.md" | tail -n +2 >readme_model.txt
  grep -v -e '// expect' -e '^// args:' "$ROOT/examples/bouncing_ball.hcc" | cmp -s - readme_model.txt ||
    fail "README's first model is not examples/bouncing_ball.hcc"
}

# --- -Wno-NAME on check and run: silences one warning; an unknown name is a usage error
# that lists the names; a run error does not print the checker's warnings a second time.
case_warning_options() {
  cat >w.hcc <<'M'
var x;
always x = 1,
always x = 2,
if x > 0 then print("t0");
M
  run 64 check -Wno-nonsense w.hcc
  err_has "unknown warning option '-Wno-nonsense'"
  err_has "ask-at-creation, reset-without-prev, overdetermined"
  run 64 run -Wbogus w.hcc --until 1 --out x.csv
  run 0 check w.hcc
  err_has "[-Wask-at-creation]"
  err_has "[-Woverdetermined]"
  run 0 check -Wno-overdetermined w.hcc
  err_has "[-Wask-at-creation]"
  grep -qF "overdetermined]" err.txt && fail "-Wno-overdetermined did not silence it"
  run 0 check -W no-overdetermined -Wno-ask-at-creation w.hcc
  [ -s err.txt ] && fail "warnings left after silencing both"
  run 70 run w.hcc --until 1 --out x.csv
  [ "$(grep -c 'warning:' err.txt)" -eq 2 ] || fail "the warnings were not printed once each"
}

# A DEM file path is read from the folder of the model file that names it, so the examples
# run from any folder: from this empty temporary folder (the model given by an absolute
# path), and from the source tree's root (by a relative path). A model on standard input
# reads a relative path from the working folder.
case_dem_path_relative_to_model() {
  run 0 run "$ROOT/examples/marsokhod/dem_drive.hcc" --until 6 --rtol 1e-10 --atol 1e-12 \
    --out run.csv
  grep -qF 'distance along the surface is 4 m: true' out.txt || fail "dem_drive did not drive 4 m"
  whole_rows run.csv
  (cd "$ROOT" && "$HCC" run examples/dem_terrain.hcc --until 4 --rtol 1e-10 --atol 1e-12 \
    --out "$WORK/run2.csv") >out.txt 2>err.txt || fail "examples/dem_terrain.hcc from the root failed"
  grep -qF 'z follows the DEM: true' out.txt || fail "dem_terrain.hcc: wrong heights"
  printf 'DemTerrain g(file = "ramp.asc");\nprint(g.height(2.5, 0))\n' >stdin.hcc
  "$HCC" run - --until 0.1 --out x.csv <stdin.hcc >out.txt 2>err.txt
  [ $? -eq 65 ] || fail "a missing DEM named on stdin did not fail with exit 65"
  err_has "terrain file 'ramp.asc' does not exist"
  cp "$ROOT/examples/data/ramp.asc" ramp.asc
  "$HCC" run - --until 0.1 --out x.csv <stdin.hcc >out.txt 2>err.txt || fail "stdin model failed"
  grep -qx '0.25' out.txt || fail "stdin model: the DEM is not read from the working folder"
}

# examples/data/parabola.asc is what examples/data/make_parabola.sh writes (the grid the
# parabola example's closed form describes).
case_parabola_dem_matches_script() {
  bash "$ROOT/examples/data/make_parabola.sh" >p.asc || fail "make_parabola.sh failed"
  cmp -s p.asc "$ROOT/examples/data/parabola.asc" || fail "parabola.asc differs from the script's output"
}

# x'' is lowered to first-order form with x' as a variable of its own: Van der Pol written
# as x'' = mu (1 - x^2) x' - x gives the same CSV (columns b.x, b.x') as the hand-written
# first-order system (b.x, b.v) within 1e-9, and x'' = -x gives x = cos t, x' = -sin t.
case_second_order_as_first_order() {
  cat >vdp2.hcc <<'M'
class V(mu = 1) {
  var x = 2;
  always x'' = mu * (1 - x^2) * x' - x
}
V b;
M
  cat >vdp1.hcc <<'M'
class V(mu = 1) {
  var x = 2, v = 0;
  always { x' = v, v' = mu * (1 - x^2) * v - x }
}
V b;
M
  run 0 run vdp2.hcc --until 20 --rtol 1e-10 --atol 1e-12 --out two.csv
  run 0 run vdp1.hcc --until 20 --rtol 1e-10 --atol 1e-12 --out one.csv
  [ "$(head -1 two.csv)" = "time,b.x,b.x'" ] || fail "header of two.csv: $(head -1 two.csv)"
  [ "$(wc -l <two.csv)" = "$(wc -l <one.csv)" ] || fail "row counts differ"
  local bad
  bad=$(paste -d, two.csv one.csv | awk -F, 'NR > 1 {
    for (i = 1; i <= 3; ++i) { d = $i - $(i + 3); if (d < 0) d = -d; if (d > 1e-9) { print NR; exit } } }')
  [ -z "$bad" ] || fail "second-order and first-order runs differ at row $bad"
  cat >osc.hcc <<'M'
var x = 1;
always x'' = -x
M
  run 0 run osc.hcc --until 10 --rtol 1e-11 --atol 1e-13 --out osc.csv
  bad=$(awk -F, 'NR > 1 { d = $2 - cos($1); e = $3 + sin($1); if (d < 0) d = -d; if (e < 0) e = -e;
    if (d > 1e-8 || e > 1e-8) { print NR ": " $0; exit } }' osc.csv)
  [ -z "$bad" ] || fail "x'' = -x is not x = cos t, x' = -sin t: row $bad"
}

# --stats shows what index reduction did: the rod of a pendulum differentiated twice (x' is
# the reduction's own derivative of x, no link equation to differentiate), the states
# chosen first (x and x' near the top, where |y| > |x|) and how often they were chosen
# afresh.
case_stats_index_reduction() {
  cat >pend.hcc <<'M'
class Pendulum(L = 1, g = 9.81, theta0 = 2.5) {
  var x = L * sin(theta0), y = -L * cos(theta0), lambda;
  always { x'' = -lambda * x, y'' = -lambda * y - g, x^2 + y^2 = L^2 }
}
Pendulum p;
M
  run 0 run pend.hcc --until 2 --rtol 1e-9 --atol 1e-11 --out p.csv --stats
  err_has "index reduction at t = 0: differentiated line 3:54 (2x); states {p.x, p.x'}"
  grep -qE "hcc: [1-9][0-9]* state re-selections" err.txt || fail "no re-selections reported"
  [ "$(head -1 p.csv)" = "time,p.x,p.x',p.y,p.y',p.lambda" ] || fail "header: $(head -1 p.csv)"
}

# A reduced mode at a tight tolerance (rtol 1e-10, where IDA's Newton used to stall on the
# index-3 pendulum: thousands of convergence failures, steps of 1e-6 s) takes no more IDA
# steps than 1.2x the same pendulum hand-reduced to index 1, agrees with it to 5e-7 at every
# row (both have a global error of about 1e-7 at rtol 1e-10 over 4 s, the swing from 2.5 rad
# being sensitive near the top) and keeps the rod to 1e-9 (docs/index_reduction.md).
case_reduced_tight_tolerance() {
  cat >pr.hcc <<'M'
class Pendulum(L = 1, g = 9.81, theta0 = 2.5) {
  var x = L * sin(theta0), y = -L * cos(theta0), lambda;
  always { x'' = -lambda * x, y'' = -lambda * y - g, x^2 + y^2 = L^2 }
}
Pendulum p;
M
  cat >ph.hcc <<'M'
class Pendulum(L = 1, g = 9.81, theta0 = 2.5) {
  var x = L * sin(theta0), y = -L * cos(theta0), u = 0, v = 0, lambda;
  always { x' = u, y' = v, u' = -lambda * x, v' = -lambda * y - g,
           u^2 + v^2 - lambda * (x^2 + y^2) - g * y = 0 }
}
Pendulum p;
M
  for tol in "1e-10 1e-12" "1e-11 1e-13"; do
    set -- $tol
    run 0 run ph.hcc --until 4 --rtol "$1" --atol "$2" --out ph.csv --stats
    local hand
    hand=$(sed -n 's/.* \([0-9]*\) IDA steps.*/\1/p' err.txt)
    run 0 run pr.hcc --until 4 --rtol "$1" --atol "$2" --out pr.csv --stats
    local reduced
    reduced=$(sed -n 's/.* \([0-9]*\) IDA steps.*/\1/p' err.txt)
    [ -n "$hand" ] && [ -n "$reduced" ] || fail "no step counts in --stats"
    [ $((reduced * 10)) -le $((hand * 12)) ] ||
      fail "rtol $1: the reduced pendulum took $reduced IDA steps, the hand-reduced one $hand"
    # time,p.x,p.x',p.y,p.y',p.lambda against time,p.x,p.y,p.u,p.v,p.lambda
    local bad
    bad=$(paste -d, pr.csv ph.csv | awk -F, 'NR > 1 { d = $2 - $8; e = $4 - $9; r = $2 * $2 + $4 * $4 - 1;
      if (d < 0) d = -d; if (e < 0) e = -e; if (r < 0) r = -r;
      if ($1 != $7 || d > 5e-7 || e > 5e-7 || r > 1e-9) { print NR ": " $0; exit } }')
    [ -z "$bad" ] || fail "rtol $1: reduced and hand-reduced pendulums differ, or the rod is off: row $bad"
  done
}

# The first row of an index-reduced run shows the initial point the interval made
# consistent, not the creation instant's zeros for what only the constraint's derivatives
# determine: x, u fixed, y and v guesses, so y = -L cos(th0), v = L w0 sin(th0) (from
# x u + y v = 0) and lambda = (u^2 + v^2 - g y) / L^2 (the constraint differentiated twice).
case_reduced_first_row() {
  cat >pg.hcc <<'M'
class Pendulum(L = 1, g = 9.81, th0 = 0.5, w0 = 0.3) {
  var x = L * sin(th0), y guess -1, u = L * w0 * cos(th0), v guess 0, lambda;
  always { x' = u, y' = v, u' = -lambda * x, v' = -lambda * y - g, x^2 + y^2 = L^2 }
}
Pendulum p;
M
  run 0 run pg.hcc --until 0.1 --dt 0.05 --out pg.csv
  # time,p.x,p.y,p.u,p.v,p.lambda
  local bad
  bad=$(awk -F, 'NR == 2 { th = 0.5; w = 0.3; g = 9.81;
      v = w * sin(th); y = -cos(th); u = w * cos(th); lam = u * u + v * v - g * y;
      dv = $5 - v; dl = $6 - lam; dy = $3 - y; if (dv < 0) dv = -dv; if (dl < 0) dl = -dl;
      if (dy < 0) dy = -dy;
      if ($1 != 0 || dy > 1e-9 || dv > 1e-7 || dl > 1e-6) print $0 " (want y " y ", v " v ", lambda " lam ")" }' pg.csv)
  [ -z "$bad" ] || fail "first row: $bad"
}

# --- hcc plot --terrain: a Marsokhod drive on a DEM (examples/data/bumps.asc) plotted over
# its hillshade. The PNG has the asked size (its IHDR), and the SVG embeds the terrain as
# an image (cairo writes an <image> element only for an image surface); bad terrain input
# gives 66 (missing), 65 (not a DEM), 64 (a bad generator spec), and a series off the map
# gives a note.
case_plot_terrain() {
  cp "$ROOT/examples/data/bumps.asc" .
  cat >drive.hcc <<'M'
import "rovers/marsokhod.hcc";
DemTerrain site(file = "bumps.asc");
Marsokhod M(x0 = 10, y0 = 10, phi0 = 0.4, terrain = site);
wait 0.5 do M.Base.BaseController.BaseDrive(1, 1.0, 0.0, 10, 3)
M
  run 0 run drive.hcc --until 4 --out drive.csv
  run 0 plot drive.csv --x M.x --y M.y --equal --terrain bumps.asc --png d.png --out d.svg \
    --width 640 --height 480
  [ -s d.png ] || fail "no d.png"
  [ "$(od -An -tx1 -j 16 -N 8 d.png | tr -d ' \n')" = 00000280000001e0 ] ||
    fail "d.png is not 640 x 480: $(od -An -tx1 -j 16 -N 8 d.png)"
  grep -q '<image' d.svg || fail "no terrain image in d.svg"
  run 0 plot drive.csv --x M.x --y M.y --out plain.svg
  grep -q '<image' plain.svg && fail "an image in a plot without --terrain"
  # the height map, and the generator with GeneratedTerrain's keys
  run 0 plot drive.csv --x M.x --y M.y --terrain bumps.asc --shade height --out h.svg
  grep -q '<image' h.svg || fail "no terrain image in h.svg"
  run 0 plot drive.csv --x M.x --y M.y --terrain-generator seed=7,size=40,cell=0.5,craters=15 \
    --out g.svg
  grep -q '<image' g.svg || fail "no terrain image in g.svg"
  [ -s err.txt ] && fail "unexpected messages"
  # bad input
  run 66 plot drive.csv --x M.x --y M.y --terrain nowhere.asc --out x.svg
  err_has "cannot read the terrain 'nowhere.asc'"
  echo "not a raster" >junk.asc
  run 65 plot drive.csv --x M.x --y M.y --terrain junk.asc --out x.svg
  err_has "is not a usable DEM"
  run 64 plot drive.csv --x M.x --y M.y --terrain-generator seed=7,depth=2 --out x.svg
  err_has "unknown key 'depth'"
  run 64 plot drive.csv --x M.x --y M.y --terrain bumps.asc --shade relief --out x.svg
  err_has "--shade must be hillshade or height"
  [ ! -e x.svg ] || fail "x.svg written after an error"
  # the drive is at x, y about 10 .. 13; a 5 m generated map leaves it outside
  run 0 plot drive.csv --x M.x --y M.y --terrain-generator seed=1,size=5,cell=0.5 --out o.svg
  err_has "are outside the terrain's map"
}

# --- Rocker-bogie rovers on soil (examples/rocker_bogie/route_soil*.hcc): from the CSV's
# columns, for each rover: its ground distance s is the length of P's path (P, the turn
# centre point, 0.089 m behind a Curiosity's chassis reference), and s equals the wheels'
# rolled distance on the arcs times (1 - the mean slip), i.e. the integral of rate minus
# that of rate x slip (trapezoids over the rows: 1e-4 relative); the slip and sinkage
# columns are there; then the paths are plotted over the crater generator and the DEM.
route_soil_check() { # CSV ROVER SOIL
  awk -F, -v R="$2" -v S="$3" '
    NR == 1 {
      for (i = 1; i <= NF; i++) col[$i] = i
      n = split(R ".x " R ".y " R ".heading " R ".s " R ".rate " R ".turn_set " S ".slip " \
                S ".sinkage[0] " S ".sinkage[5] " S ".load[0]", need, " ")
      for (j = 1; j <= n; j++) if (!(need[j] in col)) { print "no column " need[j]; bad = 1; exit }
      next
    }
    {
      t = $1; h = $(col[R ".heading"])
      px = $(col[R ".x"]) - 0.089 * cos(h); py = $(col[R ".y"]) - 0.089 * sin(h)
      f = $(col[R ".turn_set"]) ? 0 : $(col[R ".rate"]); g = f * $(col[S ".slip"])
      if (NR > 2) {
        path += sqrt((px - qx) ^ 2 + (py - qy) ^ 2)
        rolled += (t - tp) * (f + fp) / 2; lost += (t - tp) * (g + gp) / 2
      }
      qx = px; qy = py; tp = t; fp = f; gp = g; s = $(col[R ".s"])
    }
    END {
      if (bad) exit 1
      d1 = path - s; d2 = (rolled - lost) - s
      if (d1 < 0) d1 = -d1
      if (d2 < 0) d2 = -d2
      if (s < 1 || d1 > 1e-4 * s || d2 > 1e-4 * s || lost <= 0) {
        printf "s %.9g path %.9g rolled %.9g lost to slip %.9g\n", s, path, rolled, lost; exit 1
      }
    }' "$1"
}
case_route_soil() {
  run 0 run "$ROOT/examples/rocker_bogie/route_soil.hcc" --until 32 --dt 0.05 --out route.csv
  grep -qF 'A leg 3: P on the circle: true' out.txt || fail "route_soil.hcc: wrong output"
  whole_rows route.csv
  for r in A:SA B:SB; do
    msg=$(route_soil_check route.csv "${r%:*}" "${r#*:}") || fail "route.csv, rover ${r%:*}: $msg"
  done
  run 0 run "$ROOT/examples/rocker_bogie/route_soil_dem.hcc" --until 32 --dt 0.05 --out dunes.csv
  grep -qF 'C leg 3: P on the circle: true' out.txt || fail "route_soil_dem.hcc: wrong output"
  for r in C:SC D:SD; do
    msg=$(route_soil_check dunes.csv "${r%:*}" "${r#*:}") || fail "dunes.csv, rover ${r%:*}: $msg"
  done
  # the plots of docs/rovers/rocker-bogie.md, "Driving on soil"
  run 0 plot route.csv --x A.x --y A.y --label "A (a)" --x B.x --y B.y --label "B (b)" --equal \
    --terrain-generator seed=1,size=40,cell=0.5,craters=15,rocks=80 --png route.png --out route.svg
  grep -q '<image' route.svg || fail "no terrain image in route.svg"
  [ -s route.png ] || fail "no route.png"
  run 0 plot dunes.csv --x C.x --y C.y --label "C (a)" --x D.x --y D.y --label "D (b)" --equal \
    --terrain "$ROOT/examples/data/dunes.asc" --png dunes.png --out dunes.svg
  grep -q '<image' dunes.svg || fail "no terrain image in dunes.svg"
  run 0 plot dunes.csv --x time --y SC.slip --label "C slip" --x time --y SD.slip --label "D slip" \
    --out slip.svg
  [ -s slip.svg ] || fail "no slip.svg"
}

# A --record pattern that matches no variable is named in a warning (a typo in a path left
# its columns out silently); the others still select theirs.
case_record_unmatched_warns() {
  long_model
  run 0 run long.hcc --until 1 --record 'nomatch*' --record x --out rec.csv
  err_has "hcc: warning: --record 'nomatch*' matches no variable of the model"
  grep -qF -- "--record 'x'" err.txt && fail "a pattern that matched is named"
  [ "$(head -n 1 rec.csv)" = "time,x" ] || fail "rec.csv header: $(head -n 1 rec.csv)"
}

# examples/data/dunes.asc is what examples/data/make_dunes.sh writes.
case_dunes_dem_matches_script() {
  bash "$ROOT/examples/data/make_dunes.sh" >d.asc || fail "make_dunes.sh failed"
  cmp -s d.asc "$ROOT/examples/data/dunes.asc" || fail "dunes.asc differs from the script's output"
}

if ! declare -F "case_$CASE" >/dev/null; then
  echo "unknown case '$CASE'"
  exit 2
fi
"case_$CASE"
echo "ok: $CASE"
