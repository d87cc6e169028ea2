"""Errors are Python exceptions of the class their exit code implies, with the command line's messages; bad shapes
and dtypes are refused naming the argument; nothing crashes."""
import os

import numpy as np
import pytest

import morphcl


def test_the_classes_are_the_builtin_ones_users_catch():
    assert issubclass(morphcl.InputError, ValueError) and issubclass(morphcl.InputError, morphcl.Error)
    assert issubclass(morphcl.InputFileError, OSError) and issubclass(morphcl.OutputError, OSError)
    assert issubclass(morphcl.DeviceError, RuntimeError) and issubclass(morphcl.SolverError, RuntimeError)


@pytest.mark.parametrize("call, argument, code", [
    (lambda a: morphcl.linear([a, a[:5]], 3), "shapes[1]", 65),
    (lambda a: morphcl.linear([a], 3), "shapes", 64),
    (lambda a: morphcl.linear([a, a], 0), "n", 64),
    (lambda a: morphcl.linear([a, a], 3.5), "n", 64),
    (lambda a: morphcl.linear([a, a], 3, mask=np.ones(3)), "mask", 64),
    (lambda a: morphcl.linear([a, a], weights=np.ones((3, 3))), "weights", 64),
    (lambda a: morphcl.linear([a, a.astype(complex)], 3), "shapes[1]", 64),
    (lambda a: morphcl.linear([a, np.array(["x"] * 30).reshape(10, 3)], 3), "shapes[1]", 64),
    (lambda a: morphcl.affine(a, a[:, :1], 3), "b", 64),
    (lambda a: morphcl.affine(a, a, 3, decomposition="qr"), "decomposition", 64),
    (lambda a: morphcl.affine(a, a, 3, frames=[3]), "frames", 64),
    (lambda a: morphcl.affine(a, a, 3, precision="half"), "precision", 64),
    (lambda a: morphcl.affine(a, a, 3, device=7), "device", 64),
    (lambda a: morphcl.affine(a, a, 3, out=np.zeros((3, 10, 2))), "out", 64),
    (lambda a: morphcl.affine(a, a, 3, out=np.zeros((3, 3, 10)).transpose(0, 2, 1)), "out", 64),
    (lambda a: morphcl.intrinsic(a, a, 3), "p", 64),
    (lambda a: morphcl.arap(a, a, np.array([[0, 1, 10]]), 3), "faces", 64),
    (lambda a: morphcl.arap(a, a, np.array([[0.0, 1, 2]]), 3), "faces", 64),
    (lambda a: morphcl.arap(a, a, None, 3), "faces", 64),
    (lambda a: morphcl.arap(a, a, np.array([[0, 1, 2]]), 3, anchor=10), "anchor", 64),
    (lambda a: morphcl.arap(a, a, np.array([[0, 1, 2]]), 3, blocks="gpu"), "blocks", 64),
    (lambda a: morphcl.differential(a, a, np.array([[0, 1, 2]]), 3), "transition state", 64),
    (lambda a: morphcl.differential(a, a, np.array([[0, 1, 2]]), 3, onset=np.zeros(10), duration=0), "duration", 64),
    (lambda a: morphcl.write_frames("x.npy", a), "frames", 64),
    (lambda a: morphcl.write_frames("x.ply", a[None], np.array([[0, 1, 2]]), normals=np.zeros((1, 9, 3))),
     "normals", 64),
    (lambda a: morphcl.write_frames("x.pc2", a[None], np.array([[0, 1, 2]]), normals=True), "normals", 64),
    (lambda a: morphcl.normals(a, np.array([[0, 1, 2]])), "frames", 64),
    (lambda a: morphcl.normals(a[None], np.array([[0, 1]])), "faces", 64),
    (lambda a: morphcl.normals(a[None], np.array([[0, 1, 10]])), "faces", 64),
    (lambda a: morphcl.normals(a[None], None), "faces", 64),
])
def test_bad_arguments_are_refused_naming_the_argument(call, argument, code):
    a = np.random.default_rng(1).normal(size=(10, 3))
    with pytest.raises(morphcl.InputError) as e:
        call(a)
    assert argument in str(e.value)
    assert e.value.exit_code == code


def test_inputs_the_library_refuses_carry_its_message_and_code(spheres):
    a, b, faces = spheres
    bad = faces.copy()
    bad[0] = [0, 0, 1]  # a repeated corner: a degenerate triangle
    with pytest.raises(morphcl.InputError) as e:
        morphcl.arap(a, b, bad, 3)
    assert e.value.exit_code == 65 and "degenerate" in str(e.value)
    nan = a.copy()
    nan[3, 1] = np.nan
    with pytest.raises(morphcl.InputError) as e:
        morphcl.affine(nan, b, 3)
    assert e.value.exit_code == 65
    with pytest.raises(morphcl.InputError, match="float32"):
        morphcl.linear([a * 1e300, b], 3)


def test_files_raise_os_errors(tmp_path):
    with pytest.raises(morphcl.InputFileError) as e:
        morphcl.read_shape(tmp_path / "missing.obj")
    assert e.value.exit_code == 66 and "missing.obj" in str(e.value)
    # A file name that is not UTF-8 reaches the message with its bytes replaced, not as a second error.
    with pytest.raises(morphcl.InputFileError) as e:
        morphcl.read_shape(os.fsencode(tmp_path) + b"/\xff.obj")
    assert e.value.exit_code == 66 and "\ufffd.obj" in str(e.value)
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 x\n")
    with pytest.raises(morphcl.InputError) as e:
        morphcl.read_shape(tmp_path / "bad.obj")
    assert "bad.obj" in str(e.value)
    (tmp_path / "file").write_text("")
    with pytest.raises(morphcl.OutputError) as e:
        morphcl.write_frames(tmp_path / "file" / "x.npy", np.zeros((2, 3, 3)))
    assert e.value.exit_code in (73, 74)
    assert not any(n.startswith("x.npy") for n in os.listdir(tmp_path))


def test_devices_that_do_not_exist_raise_device_errors(spheres):
    a, b, _ = spheres
    with pytest.raises(morphcl.DeviceError) as e:
        morphcl.affine(a, b, 3, device="no such device anywhere")
    assert e.value.exit_code == 69 and "no such device anywhere" in str(e.value)


def test_frames_that_overflow_are_refused_not_returned(spheres):
    a, b, _ = spheres
    with pytest.raises(morphcl.SolverError) as e:
        morphcl.linear([a * 1e300, b * 1e300], weights=[[1e10, 1e10]], precision="float64")
    assert e.value.exit_code == 70 and "frame 0" in str(e.value)
