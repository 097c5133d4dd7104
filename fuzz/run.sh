#!/usr/bin/env bash
# Runs every fuzz target (or those named) for SECONDS each (default 180), one after the other, on
# one core. Needs cargo-fuzz (`cargo install cargo-fuzz`); on a stable toolchain RUSTC_BOOTSTRAP=1
# lets it pass its -Z flags. New inputs go to fuzz/corpus/<target> (not committed), crashes to
# fuzz/artifacts/<target>; fixed crashes become tests in tests/bad_input.rs (tests/corpus/).
set -euo pipefail
cd "$(dirname "$0")"
SECONDS_EACH=${SECONDS_EACH:-180}
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(gltf gltf_structured obj image profile scene)
export RUSTC_BOOTSTRAP=1
cargo fuzz build -O -a -s none
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "seeds/$t"
  echo "== $t: ${SECONDS_EACH}s"
  cargo fuzz run -O -a -s none "$t" "corpus/$t" "seeds/$t" -- \
    -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 2>&1 \
    | grep -E "^(#[0-9]+.*(DONE|INITED)|stat::|==|SUMMARY|Done)|panicked|Crash|crash-|ERROR" || true
done
