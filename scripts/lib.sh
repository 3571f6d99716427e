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
