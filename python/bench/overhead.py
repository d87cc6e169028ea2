"""The Python module's overhead over the C++ API: 64 frames of 100 000 vertices blended on the default device,
morphcl.linear(..., out=) against bench_blend's BM_blend_api_into_array (the library's blend() into an array), and
morphcl.linear without out= against BM_blend_api_into_new_array (into an array allocated per call), side by side.

    PYTHONPATH=build/python python3 python/bench/overhead.py build/bench/morphcl_bench_blend
"""
import json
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
    return 1e3 * min(times)


def cpp_ms(bench, name):
    done = subprocess.run([bench, f"--benchmark_filter={name}/", "--benchmark_format=json",
                           f"--benchmark_repetitions={REPEATS // 3}"], capture_output=True, text=True, check=True)
    runs = json.loads(done.stdout)["benchmarks"]
    return min(r["real_time"] for r in runs if r.get("run_type") == "iteration")


def main():
    bench = sys.argv[1] if len(sys.argv) > 1 else "build/bench/morphcl_bench_blend"
    out = np.empty((FRAMES, V, 3), dtype=np.float32)
    results = {}
    # Interleaved, three times, the best of each kept (the machine is shared: its noise only ever adds time).
    for _ in range(3):
        results.setdefault("cpp", []).append(cpp_ms(bench, "BM_blend_api_into_array"))
        results.setdefault("cpp_new", []).append(cpp_ms(bench, "BM_blend_api_into_new_array"))
        results.setdefault("python_out", []).append(python_ms(out=out))
        results.setdefault("python_new", []).append(python_ms())
    for key, cpp_key, label, cpp_label in (
            ("python_out", "cpp", "morphcl.linear(out=)", "C++ blend() into an array"),
            ("python_new", "cpp_new", "morphcl.linear (new array)", "C++ blend() into a new array")):
        ms, cpp = min(results[key]), min(results[cpp_key])
        print(f"{label}: {ms:.2f} ms = {FRAMES / ms * 1e3:.0f} frames/s, {ms / cpp:.3f}x {cpp_label} "
              f"({cpp:.2f} ms = {FRAMES / cpp * 1e3:.0f} frames/s)")
    print(f"device: {morphcl.devices()[0]['name']}")


if __name__ == "__main__":
    main()
