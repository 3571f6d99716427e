# Shared by the scripts: paths, ccache, and a configure+build helper. Sourced, not run.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="${HCC_JOBS:-$(nproc)}"
# A fixed cache folder outside the clone, so clean clones (CI) reuse earlier compiles.
export CCACHE_DIR="${CCACHE_DIR:-${HOME:-/tmp}/.cache/hybridcc-ccache}"
export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-5G}"
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi

step() { printf '\n==> %s\n' "$*"; }

# build DIR [cmake args...]: configure (once) and build DIR with Ninja.
build() {
  local dir="$1"; shift
  cmake -S "$ROOT" -B "$dir" -G Ninja "${LAUNCHER[@]}" "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log"; echo "configure failed: $dir" >&2; return 1; }
  cmake --build "$dir" -j "$JOBS"
}

# The folders holding .hcc models that exist in this checkout.
model_dirs() {
  for d in "$ROOT/tests/language" "$ROOT/examples" "$ROOT/rovers"; do
    [ -d "$d" ] && printf '%s\n' "$d"
  done
}

# fuzz_build: configure and build the libFuzzer targets (clang, ASan+UBSan) in build/fuzz.
fuzz_build() {
  mkdir -p "$ROOT/build"
  build "$ROOT/build/fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHCC_FUZZ=ON \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
}

# fuzz_seeds DIR: (re)fill DIR with every .hcc model of the checkout and the kept fuzz
# regressions (the seed corpus).
fuzz_seeds() {
  rm -rf "$1"; mkdir -p "$1"
  find $(model_dirs) "$ROOT/tests/fuzz/regressions" -name '*.hcc' \
    -exec cp --backup=numbered -t "$1" {} +
}

# fuzz_target NAME SECONDS CORPUS [libFuzzer args...]: runs build/fuzz's target NAME for
# SECONDS on CORPUS (grown) and the seeds, with the limits below; a crash, sanitizer
# report, timeout or memory blow-up leaves the input in build/fuzz/artifacts/ and makes
# this return non-zero. The full log is build/fuzz/NAME.log.
# Limits: an input may run 30 s (the rover models take ~15 s under the sanitizers and
# coverage) and use 2 GB; inputs up to 64 KB (the largest test model is ~9 KB).
fuzz_target() {
  local name="$1" seconds="$2" corpus="$3"; shift 3
  local dir="$ROOT/build/fuzz" log="$ROOT/build/fuzz/$name.log"
  mkdir -p "$corpus" "$dir/artifacts"
  local rc=0
  "$dir/tests/fuzz/$name" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 \
    -max_len=65536 -dict="$ROOT/tests/fuzz/hcc.dict" -artifact_prefix="$dir/artifacts/$name-" \
    -print_final_stats=1 "$@" "$corpus" "$dir/seeds" >"$log" 2>&1 || rc=$?
  if [ "$rc" != 0 ]; then
    tail -n 80 "$log"
    echo "fuzz: $name FOUND A PROBLEM (exit $rc); the input is in $dir/artifacts/, the log $log" >&2
    return "$rc"
  fi
  grep -E '^(Done|stat::)' "$log" || true
  echo "fuzz: $name: no crash, hang or sanitizer report in $seconds s"
}
