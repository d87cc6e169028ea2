#!/usr/bin/env bash
# Fuzzes every reader: configures and builds the libFuzzer targets of fuzz/ in build-fuzz/ (clang, AddressSanitizer,
# UBSan), then runs each target for SECONDS (default 20) over a copy of its seed corpus fuzz/corpus/<name>/ (the
# committed seeds are never changed). Exits 1 if any target finds a crash, a sanitizer report, an escaped exception,
# a timeout or an out-of-memory; the input that did it is kept as build-fuzz/findings/<name>/crash-* (or timeout-*,
# oom-*, leak-*), and `build-fuzz/fuzz/fuzz_<name> FILE` replays it.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET]
# Environment: BUILD_DIR (default build-fuzz), FUZZ_CXX (default clang++-14), FUZZ_TARGETS (names, space-separated;
# default all), FUZZ_RSS_MB (default 2048), FUZZ_TIMEOUT (seconds per input, default 10).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-20}
build_dir=${BUILD_DIR:-build-fuzz}
rss_mb=${FUZZ_RSS_MB:-2048}
timeout=${FUZZ_TIMEOUT:-10}
case "$seconds" in
  '' | *[!0-9]*)
    echo "fuzz: SECONDS_PER_TARGET must be a whole number, not '$seconds'" >&2
    exit 64
    ;;
esac

all_targets=(obj off ply_ascii ply_binary polygon mask onset anchors weights pc2 mdd npy usda glb shard msh medit vtu
  tetgen)
read -r -a targets <<<"${FUZZ_TARGETS:-${all_targets[*]}}"

start=$(date +%s)
# The library's tests and benchmarks are not built here; -O2 with assertions kept (no NDEBUG), so Eigen checks too.
CXX=${FUZZ_CXX:-clang++-14} cmake -S . -B "$build_dir" -G Ninja -DMORPHCL_FUZZ=ON -DMORPHCL_BUILD_TESTS=OFF \
  -DMORPHCL_BUILD_BENCH=OFF -DMORPHCL_PYTHON=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" >/dev/null
# shellcheck disable=SC2046
cmake --build "$build_dir" --parallel "$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")
echo "fuzz: built in $(($(date +%s) - start)) s"

# Each target writes its inputs to a file of its own under TMPDIR (a crashed one leaves it behind): kept in the build
# folder, and emptied here.
export TMPDIR="$build_dir/tmp"
mkdir -p "$TMPDIR"
rm -f "$TMPDIR"/morphcl-fuzz-*
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=()
printf '%-11s %12s %9s %8s  %s\n' target executions exec/s corpus result
for name in "${targets[@]}"; do
  exe="$build_dir/fuzz/fuzz_$name"
  corpus="$build_dir/corpus/$name"
  findings="$build_dir/findings/$name"
  log="$build_dir/logs/$name.log"
  rm -rf "$corpus"
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  cp fuzz/corpus/"$name"/* "$corpus"/
  args=(-max_total_time="$seconds" -rss_limit_mb="$rss_mb" -timeout="$timeout" -print_final_stats=1
    -artifact_prefix="$findings/")
  [ -f "fuzz/dict/$name.dict" ] && args+=(-dict="fuzz/dict/$name.dict")
  status=0
  "$exe" "${args[@]}" "$corpus" >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  units=$(find "$corpus" -type f | wc -l)
  if [ "$status" -eq 0 ]; then
    result=ok
  else
    result="FAILED (exit $status; log $log)"
    failed+=("$name")
  fi
  printf '%-11s %12s %9s %8s  %s\n' "$name" "${runs:-?}" "${rate:-?}" "$units" "$result"
  if [ "$status" -ne 0 ]; then
    # The first report, once: libFuzzer repeats some lines.
    grep -E "^(==[0-9]+== ?ERROR|SUMMARY|morphcl fuzz|.*runtime error|terminate called|  what\(\)|Test unit written)" \
      "$log" | awk '!seen[$0]++' | head -n 8 >&2 || true
  fi
done
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, $(($(date +%s) - start)) s in all (build included)"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]} (inputs under $build_dir/findings/)" >&2
  exit 1
fi
