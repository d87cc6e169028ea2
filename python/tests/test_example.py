"""The example script runs and writes what it says."""
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def test_the_data_set_example_writes_its_arrays_and_figure(tmp_path):
    script = os.path.join(HERE, "..", "examples", "morph_dataset.py")
    done = subprocess.run([sys.executable, script, str(tmp_path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    for method in ("linear", "affine", "arap"):
        array = np.load(tmp_path / f"{method}.npy")
        assert array.shape == (32, 642, 3) and array.dtype == np.float32 and np.isfinite(array).all()
    # The PNG signature, and a figure of some size.
    png = (tmp_path / "morphs.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
