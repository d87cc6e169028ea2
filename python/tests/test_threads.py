"""Device work runs with the GIL released, and Ctrl-C stops a long run at its next block."""
import signal
import subprocess
import sys
import threading
import time

import numpy as np

import morphcl


def test_other_python_threads_run_while_a_method_computes(rng):
    a, b = rng.normal(size=(100_003, 3)), rng.normal(size=(100_003, 3))
    morphcl.linear([a, b], 2)  # the device opened first
    state = {"inside": None, "done": None}

    def work():
        state["inside"] = time.monotonic()
        morphcl.linear([a, b], 400)  # hundreds of milliseconds in C++
        state["done"] = time.monotonic()

    worker = threading.Thread(target=work)
    # The times at which this thread ran while the call was under way.
    seen = []
    worker.start()
    while state["done"] is None:
        if state["inside"] is not None:
            seen.append(time.monotonic())
        time.sleep(0)
    worker.join()
    during = [t for t in seen if state["inside"] <= t <= state["done"]]
    times = [state["inside"]] + during + [state["done"]]
    longest_wait = max(b - a for a, b in zip(times, times[1:]))
    call = state["done"] - state["inside"]
    # With the GIL held for the whole call this thread would wait for all of it at once; released, it runs between
    # the scheduler's turns, however loaded the machine: its longest wait is a small part of the call.
    assert len(during) > 10 and longest_wait < 0.5 * call, \
        f"the main thread ran {len(during)} times in a {call:.3f} s call, waiting up to {longest_wait:.3f} s"


def interrupted_after_a_second(body):
    """Runs `body` (Python, with morphcl imported) in a child, sends it SIGINT a second after it starts, and returns
    its exit code and output: 3 and "interrupted" when KeyboardInterrupt reached it."""
    script = ("import morphcl, numpy as np, sys\n"
              "try:\n"
              + "".join(f"    {line}\n" for line in body) +
              "except KeyboardInterrupt:\n"
              "    print('interrupted', flush=True); sys.exit(3)\n"
              "print('finished')\n")
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(1.0)
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=60)
    finally:
        child.kill()
    return child.returncode, out


def test_ctrl_c_stops_a_long_run_into_an_array_at_a_block():
    # 2 000 frames of a 100 002-vertex polygon: about ten seconds, in blocks of 20 frames.
    code, out = interrupted_after_a_second([
        "p, q = morphcl.bent_arm(0.3, 50_000), morphcl.bent_arm(2.5, 50_000)",
        "print('started', flush=True)",
        "morphcl.intrinsic(p, q, 2000)"])
    assert code == 3 and "interrupted" in out


def test_ctrl_c_stops_a_stream():
    code, out = interrupted_after_a_second([
        "a = np.random.default_rng(1).normal(size=(100_003, 3))",
        "print('started', flush=True)",
        "for first, block in morphcl.linear_blocks([a, 2 * a], 1_000_000): pass"])
    assert code == 3 and "interrupted" in out
