#!/usr/bin/env bash
# Line coverage of host/ and solvers/ by the whole test suite: a Debug build instrumented with --coverage in a
# folder of its own (build-coverage/, or BUILD_DIR), every ctest entry, then gcovr. Prints the summary and writes
# BUILD_DIR/coverage.txt (per file) and BUILD_DIR/coverage.html. CTEST_ARGS passes options to ctest (e.g.
# CTEST_ARGS="-L host", or "--timeout 300": a test killed by its timeout leaves no coverage). At -O1 with assertions
# (at -O0 the solver tests ran past ctest's timeout and left no coverage). gcovr before 8 (Debian 12 has 5.2)
# cannot merge a header's functions and lines across translation units, so an older one is replaced by gcovr from
# PyPI in BUILD_DIR/gcovr-venv. A source line counts once, covered when any instantiation of its template ran it
# (--merge-lines): without it gcovr counts a template's line once per instantiation and translation unit, so a
# line the tests ran shows as missed in every copy of it that a test did not drive down that path (batched_pcg's
# lines counted 4 to 8 times).
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${BUILD_DIR:-build-coverage}
gcovr=gcovr
if ! command -v gcovr > /dev/null || ! gcovr --help | grep -q -- --merge-lines; then
  gcovr="$build_dir/gcovr-venv/bin/gcovr"
  if [ ! -x "$gcovr" ]; then
    mkdir -p "$build_dir"
    python3 -m venv "$build_dir/gcovr-venv"
    "$build_dir/gcovr-venv/bin/pip" install -q "gcovr>=8,<9"
  fi
fi

# Atomic counters: tests run several threads (the writer, PoCL's), whose plain counter updates race.
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DMORPHCL_BUILD_BENCH=OFF -DMORPHCL_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS="-O1 --coverage -fprofile-update=atomic" -DCMAKE_EXE_LINKER_FLAGS="--coverage"
cmake --build "$build_dir" --parallel "$(nproc)"
find "$build_dir" -name '*.gcda' -delete

# A failing test still leaves its coverage; the script reports it and exits non-zero after the summary.
status=0
# shellcheck disable=SC2086
# Not the package tests: the downstream project cannot link the instrumented library without --coverage of its own.
ctest --test-dir "$build_dir" --parallel "$(nproc)" --output-on-failure -LE package ${CTEST_ARGS:-} || status=$?

"$gcovr" --root . --object-directory "$build_dir" --exclude-directories "$build_dir/package-test" \
  --filter 'host/' --filter 'solvers/' --merge-mode-functions separate --merge-lines \
  --gcov-ignore-errors=no_working_dir_found --gcov-ignore-parse-errors=negative_hits.warn_once_per_file \
  --txt "$build_dir/coverage.txt" --html-details "$build_dir/coverage.html" --print-summary
[ "$status" -eq 0 ] || echo "coverage: some tests failed (ctest exit $status); the numbers above include them" >&2
exit "$status"
