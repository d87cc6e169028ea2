"""Shared fixtures of the Python tests: seeded random inputs (the seed is printed), the command line, shapes."""
import os
import subprocess

import numpy as np
import pytest

import morphcl


@pytest.fixture
def rng(request):
    """A generator seeded from the test's name, or $MORPHCL_SEED; the seed is printed (pytest shows it on failure)."""
    seed = int(os.environ.get("MORPHCL_SEED", "0")) or (abs(hash(request.node.name)) % (2**31))
    print(f"seed {seed} (rerun with MORPHCL_SEED={seed})")
    return np.random.default_rng(seed)


@pytest.fixture(scope="session")
def morphcl_exe():
    """The command line the module's library is built with (ctest passes it as $MORPHCL_EXE)."""
    exe = os.environ.get("MORPHCL_EXE", "")
    assert exe and os.access(exe, os.X_OK), "set MORPHCL_EXE to the morphcl binary of the same build"
    return exe


def run_cli(exe, *args):
    """Runs the command line quietly and returns its exit code, failing the test with its stderr on a surprise."""
    done = subprocess.run([exe, *map(str, args), "-q"], capture_output=True, text=True)
    assert done.returncode == 0, f"morphcl {' '.join(map(str, args))}: exit {done.returncode}\n{done.stderr}"
    return done


def write_obj(path, V, F):
    """An OBJ of V (%.17g: read back exactly) and F (1-based in the file)."""
    with open(path, "w") as f:
        for v in V:
            f.write("v " + " ".join(f"{x:.17g}" for x in v) + "\n")
        for t in F:
            f.write("f " + " ".join(str(int(i) + 1) for i in t) + "\n")


def write_polygon(path, V):
    with open(path, "w") as f:
        for v in V:
            f.write(" ".join(f"{x:.17g}" for x in v) + "\n")


def write_values(path, values, fmt="{:.17g}"):
    with open(path, "w") as f:
        for x in values:
            f.write(fmt.format(x) + "\n")


@pytest.fixture(scope="session")
def spheres():
    """A level-3 icosphere (642 vertices) and a bumped, turned copy: (a, b, faces)."""
    a, faces = morphcl.icosphere(3)
    b, faces_b = morphcl.bumpy_sphere(3, 0.7)
    assert np.array_equal(faces, faces_b)
    return a, b, faces
