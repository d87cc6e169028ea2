"""The Python module's overhead over the C++ API: 64 frames of 100 000 vertices blended on the default device,
morphcl.linear(..., out=) against bench_blend's BM_blend_api_into_array (the library's blend() into an array),
side by side in one run.

    PYTHONPATH=build/python python3 python/bench/overhead.py build/bench/bench_blend
"""
import json
import statistics
import subprocess
import sys
import time

import numpy as np

import morphcl

V, FRAMES, REPEATS = 100_000, 64, 30


def python_ms(**kwargs):
    rng = np.random.default_rng(12345)
    a, b = rng.uniform(-1, 1, size=(V, 3)), rng.uniform(-1, 1, size=(V, 3))
    morphcl.linear([a, b], FRAMES, **kwargs)  # the device and its programs, opened once per process
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        morphcl.linear([a, b], FRAMES, **kwargs)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def cpp_ms(bench):
    done = subprocess.run([bench, "--benchmark_filter=BM_blend_api_into_array", "--benchmark_format=json",
                           f"--benchmark_repetitions={REPEATS // 3}", "--benchmark_report_aggregates_only=true"],
                          capture_output=True, text=True, check=True)
    runs = json.loads(done.stdout)["benchmarks"]
    return next(r["real_time"] for r in runs if r.get("aggregate_name") == "median")


def main():
    bench = sys.argv[1] if len(sys.argv) > 1 else "build/bench/bench_blend"
    out = np.empty((FRAMES, V, 3), dtype=np.float32)
    results = {}
    # Interleaved, twice, so that the machine's drift falls on both.
    for _ in range(2):
        results.setdefault("cpp", []).append(cpp_ms(bench))
        results.setdefault("python_out", []).append(python_ms(out=out))
        results.setdefault("python_new", []).append(python_ms())
    cpp = min(results["cpp"])
    for key, label in (("python_out", "morphcl.linear(out=)"), ("python_new", "morphcl.linear (new array)")):
        ms = min(results[key])
        print(f"{label}: {ms:.2f} ms = {FRAMES / ms * 1e3:.0f} frames/s, {ms / cpp:.3f}x the C++ API")
    print(f"C++ blend() into an array: {cpp:.2f} ms = {FRAMES / cpp * 1e3:.0f} frames/s")
    print(f"device: {morphcl.devices()[0]['name']}")


if __name__ == "__main__":
    main()
