#!/usr/bin/env bash
# Every ctest entry of a Catch test binary runs exactly one of its test cases, and would fail if it matched none.
#
# catch_discover_tests turns each name that `--list-test-names-only` prints into a ctest entry; a ';' in a name
# splits it into two entries that match no test case, and Catch exits 0 when nothing matched unless it is given
# `-w NoTests`. This script fails on any test case name with a ';', on any ctest entry whose name or test spec is
# not one of its binary's test case names, on any entry run without `-w NoTests`, and on any test case without an
# entry. Usage: scripts/check_ctest_names.sh [BUILD_DIR] (default: build).
set -euo pipefail
build_dir=${1:-build}
json=$(mktemp)
trap 'rm -f "$json"' EXIT
ctest --test-dir "$build_dir" --show-only=json-v1 > "$json"
python3 - "$json" <<'EOF'
import json, os, subprocess, sys

tests = json.load(open(sys.argv[1]))["tests"]
problems, names_of, entries = [], {}, 0


def catch_names(exe):
    if exe not in names_of:
        if not os.path.isfile(exe):
            problems.append(f"{exe}: no such test binary (not built?)")
            names_of[exe] = []
            return names_of[exe]
        out = subprocess.run([exe, "--list-test-names-only"], capture_output=True, text=True)
        if out.returncode < 0:
            problems.append(f"{exe} --list-test-names-only: signal {-out.returncode}")
        names_of[exe] = [line for line in out.stdout.splitlines() if line]
        for name in names_of[exe]:
            if ";" in name:
                problems.append(f"test case name with a ';' (ctest would split it): {name!r}")
    return names_of[exe]


def unescape(spec):
    # CatchAddTests escapes ',', '[' and ']' so that Catch reads them as part of the name.
    for c in ",[]":
        spec = spec.replace("\\" + c, c)
    return spec


used = {}
for t in tests:
    command = t.get("command") or []
    name = t["name"]
    if not command:
        problems.append(f"ctest entry without a command (binary not built?): {name!r}")
        continue
    exe = command[0]
    if not os.path.basename(exe).startswith("morphcl_tests_"):
        continue  # not a Catch binary (package tests, cmake checks)
    entries += 1
    names = catch_names(exe)
    spec = unescape(command[1]) if len(command) > 1 else ""
    if name not in names:
        problems.append(f"ctest entry {name!r} is not a test case of {os.path.basename(exe)}")
    if spec != name:
        problems.append(f"ctest entry {name!r} runs the test spec {spec!r}")
    args = command[2:]
    if not any(args[i] in ("-w", "--warn") and args[i + 1] == "NoTests" for i in range(len(args) - 1)):
        problems.append(f"ctest entry {name!r} runs without -w NoTests: matching nothing would pass")
    used.setdefault(exe, set()).add(name)

for exe, names in names_of.items():
    for name in names:
        if name not in used.get(exe, set()):
            problems.append(f"test case {name!r} of {os.path.basename(exe)} has no ctest entry")

if entries == 0:
    problems.append("no ctest entry runs a Catch test binary")
for p in problems:
    print("check_ctest_names:", p, file=sys.stderr)
if problems:
    sys.exit(1)
print(f"check_ctest_names: {entries} ctest entries, each one test case of "
      f"{', '.join(sorted(os.path.basename(e) for e in names_of))}")
EOF
