"""Every method from Python makes the frames the command line writes to NPY for the same inputs and options: the same
library underneath, the same device and precision, so the same bits."""
import numpy as np
import pytest

import morphcl
from conftest import run_cli, write_obj, write_polygon, write_values


@pytest.fixture
def mesh_files(tmp_path, spheres):
    a, b, faces = spheres
    write_obj(tmp_path / "a.obj", a, faces)
    write_obj(tmp_path / "b.obj", b, faces)
    # The frames are made from what the files hold (exact: %.17g), as the command line reads them.
    va, fa = morphcl.read_shape(tmp_path / "a.obj")
    vb, fb = morphcl.read_shape(tmp_path / "b.obj")
    np.testing.assert_array_equal(va, a)
    np.testing.assert_array_equal(fa, faces)
    return tmp_path, va, vb, fa


def assert_same_frames(want, call):
    """call(out) makes the frames the command line wrote (want). The solving methods place their frames on the host
    in double, which the command line's NPY keeps ('<f8'); the module rounds them to the precision asked for, or
    fills a float64 out= with them unrounded."""
    got = call(None)
    np.testing.assert_array_equal(got, want.astype(got.dtype))
    exact = call(np.empty(want.shape, dtype=want.dtype))
    np.testing.assert_array_equal(exact, want)


def cli_frames(exe, tmp_path, *args):
    out = tmp_path / "cli.npy"
    run_cli(exe, *args, "-o", out)
    return np.load(out)


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_linear_with_a_mask(morphcl_exe, mesh_files, precision):
    tmp, a, b, faces = mesh_files
    mask = np.clip(a[:, 0] + 0.5, 0, 1)
    write_values(tmp / "mask.txt", mask)
    want = cli_frames(morphcl_exe, tmp, "linear", tmp / "a.obj", tmp / "b.obj", "-n", 17, "--mask", tmp / "mask.txt",
                      "--precision", "double" if precision == "float64" else "float")
    got = morphcl.linear([a, b], 17, mask=mask, precision=precision)
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)


def test_linear_with_weights(morphcl_exe, mesh_files, rng):
    tmp, a, b, faces = mesh_files
    c = a * 1.5
    write_obj(tmp / "c.obj", c, faces)
    weights = rng.uniform(0, 1, size=(3, 3))
    np.savetxt(tmp / "w.txt", weights, fmt="%.17g")
    want = cli_frames(morphcl_exe, tmp, "linear", tmp / "a.obj", tmp / "b.obj", tmp / "c.obj", "--weights",
                      tmp / "w.txt")
    np.testing.assert_array_equal(morphcl.linear([a, b, c], weights=weights), want)


def test_affine(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    want = cli_frames(morphcl_exe, tmp, "affine", tmp / "a.obj", tmp / "b.obj", "-n", 17, "--frames", "2-9:3,17")
    np.testing.assert_array_equal(morphcl.affine(a, b, 17, frames=[1, 4, 7, 16]), want)
    want = cli_frames(morphcl_exe, tmp, "affine", tmp / "a.obj", tmp / "b.obj", "-n", 3, "--decomposition", "svd",
                      "--device", "reference")
    np.testing.assert_array_equal(morphcl.affine(a, b, 3, decomposition="svd", device="reference"), want)


def test_intrinsic(morphcl_exe, tmp_path):
    p, q = morphcl.bent_arm(0.2, 45), morphcl.bent_arm(2.0, 45)
    write_polygon(tmp_path / "p.txt", p)
    write_polygon(tmp_path / "q.txt", q)
    want = cli_frames(morphcl_exe, tmp_path, "intrinsic", tmp_path / "p.txt", tmp_path / "q.txt", "-n", 17,
                      "--anchor", "vertex:3")
    np.testing.assert_array_equal(morphcl.intrinsic(p, q, 17, anchor=3), want)


def test_differential_with_onsets_solved_per_frame(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    onset = np.clip(a[:, 1] * 0.5 + 0.3, 0, 1)
    write_values(tmp / "onset.txt", onset)
    want = cli_frames(morphcl_exe, tmp, "differential", tmp / "a.obj", tmp / "b.obj", "-n", 17, "--onset",
                      tmp / "onset.txt", "--duration", 0.4)
    assert want.dtype == np.float64
    assert_same_frames(want, lambda out: morphcl.differential(a, b, faces, 17, onset=onset, duration=0.4, out=out))


def test_differential_with_a_mask_and_anchors(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    mask = (a[:, 2] > 0).astype(float)
    anchors = np.flatnonzero(a[:, 2] < -0.5)
    write_values(tmp / "mask.txt", mask)
    write_values(tmp / "anchors.txt", anchors, "{:d}")
    want = cli_frames(morphcl_exe, tmp, "differential", tmp / "a.obj", tmp / "b.obj", "-n", 7, "--mask",
                      tmp / "mask.txt", "--anchors", tmp / "anchors.txt", "--laplacian", "cotangent")
    assert_same_frames(want, lambda out: morphcl.differential(a, b, faces, 7, mask=mask, anchors=anchors,
                                                              laplacian="cotangent", out=out))


def test_arap(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    want = cli_frames(morphcl_exe, tmp, "arap", tmp / "a.obj", tmp / "b.obj", "-n", 17)
    assert_same_frames(want, lambda out: morphcl.arap(a, b, faces, 17, out=out))
    want = cli_frames(morphcl_exe, tmp, "arap", tmp / "a.obj", tmp / "b.obj", "-n", 3, "--device", "reference",
                      "--anchor", "vertex:7")
    assert_same_frames(want, lambda out: morphcl.arap(a, b, faces, 3, device="reference", anchor=7, out=out))
    # Blocks kept on the device, as the command line keeps them.
    want = cli_frames(morphcl_exe, tmp, "arap", tmp / "a.obj", tmp / "b.obj", "-n", 7, "--blocks", "device")
    assert_same_frames(want, lambda out: morphcl.arap(a, b, faces, 7, blocks="device", out=out))


@pytest.mark.parametrize("extension", ["npy", "pc2", "mdd", "usda", "glb"])
def test_write_frames_writes_the_files_the_command_line_writes(morphcl_exe, mesh_files, extension):
    tmp, a, b, faces = mesh_files
    run_cli(morphcl_exe, "linear", tmp / "a.obj", tmp / "b.obj", "-n", 5, "-o", tmp / f"cli.{extension}")
    frames = morphcl.linear([a, b], 5)
    written = morphcl.write_frames(tmp / f"py.{extension}", frames, faces)
    assert written == [str(tmp / f"py.{extension}")]
    assert (tmp / f"py.{extension}").read_bytes() == (tmp / f"cli.{extension}").read_bytes()


@pytest.mark.parametrize("extension", ["glb", "ply", "obj"])
def test_write_frames_with_normals_writes_what_the_command_line_writes(morphcl_exe, mesh_files, extension):
    tmp, a, b, faces = mesh_files
    run_cli(morphcl_exe, "linear", tmp / "a.obj", tmp / "b.obj", "-n", 3, "--normals", "-o",
            tmp / f"cli.{extension}")
    frames = morphcl.linear([a, b], 3)
    computed = morphcl.write_frames(tmp / f"py.{extension}", frames, faces, normals=True)
    given = morphcl.write_frames(tmp / f"given.{extension}", frames, faces, normals=morphcl.normals(frames, faces))
    assert len(computed) == len(given) == (1 if extension == "glb" else 3)
    for path, other in zip(computed, given):
        name = path.rsplit("/", 1)[1].replace("py", "cli")
        assert open(path, "rb").read() == (tmp / name).read_bytes() == open(other, "rb").read()


def test_write_frames_writes_sequences(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    run_cli(morphcl_exe, "linear", tmp / "a.obj", tmp / "b.obj", "-n", 3, "-o", tmp / "cli.ply")
    written = morphcl.write_frames(tmp / "py.ply", morphcl.linear([a, b], 3), faces)
    assert [p.rsplit("/", 1)[1] for p in written] == ["py.0001.ply", "py.0002.ply", "py.0003.ply"]
    for k in range(1, 4):
        assert (tmp / f"py.000{k}.ply").read_bytes() == (tmp / f"cli.000{k}.ply").read_bytes()
    # format= overrides what a folder would default to.
    written = morphcl.write_frames(tmp / "folder", morphcl.linear([a, b], 2), faces, format="off")
    assert [p.rsplit("/", 1)[1] for p in written] == ["frame.0001.off", "frame.0002.off"]


@pytest.mark.parametrize("extension", ["txt", "svg", "npy", "pc2"])
def test_write_frames_writes_polygon_frames_as_the_command_line_does(morphcl_exe, tmp_path, extension):
    p, q = morphcl.bent_arm(0.2, 9), morphcl.bent_arm(1.2, 9)
    write_polygon(tmp_path / "p.txt", p)
    write_polygon(tmp_path / "q.txt", q)
    run_cli(morphcl_exe, "linear", tmp_path / "p.txt", tmp_path / "q.txt", "-n", 3, "-o", tmp_path / f"cli.{extension}")
    written = morphcl.write_frames(tmp_path / f"py.{extension}", morphcl.linear([p, q], 3))
    cli = sorted(n for n in tmp_path.iterdir() if n.name.startswith("cli."))
    assert len(written) == len(cli) == (1 if extension in ("npy", "pc2") else 3)
    for mine, theirs in zip(sorted(written), cli):
        assert open(mine, "rb").read() == theirs.read_bytes()


def test_write_frames_writes_obj_sequences(morphcl_exe, mesh_files):
    tmp, a, b, faces = mesh_files
    run_cli(morphcl_exe, "linear", tmp / "a.obj", tmp / "b.obj", "-n", 2, "-o", tmp / "cli.%02d.obj")
    written = morphcl.write_frames(tmp / "py.%02d.obj", morphcl.linear([a, b], 2), faces)
    assert [p.rsplit("/", 1)[1] for p in written] == ["py.01.obj", "py.02.obj"]
    for k in (1, 2):
        assert (tmp / f"py.0{k}.obj").read_bytes() == (tmp / f"cli.0{k}.obj").read_bytes()


def test_a_skeleton_reads_as_segments_and_morphs_as_the_command_line_does(morphcl_exe, tmp_path, rng):
    # A random tree of 93 vertices: vertex i hangs from an earlier one.
    n = 93
    parents = [int(rng.integers(0, i)) for i in range(1, n)]
    a = np.zeros((n, 3))
    for i, p in enumerate(parents, start=1):
        a[i] = a[p] + rng.normal(size=3)
    b = a + 0.3 * np.sin(a[:, [1, 2, 0]])
    for name, v in (("a.obj", a), ("b.obj", b)):
        with open(tmp_path / name, "w") as f:
            f.writelines(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in v)
            f.writelines(f"l {p + 1} {i + 1}\n" for i, p in enumerate(parents, start=1))
    va, segments = morphcl.read_shape(tmp_path / "a.obj")
    vb, _ = morphcl.read_shape(tmp_path / "b.obj")
    np.testing.assert_array_equal(va, a)
    np.testing.assert_array_equal(segments, np.array([(p, i) for i, p in enumerate(parents, start=1)]))
    assert segments.shape == (n - 1, 2) and segments.dtype == np.int32
    onset = rng.uniform(0, 0.5, size=n)
    write_values(tmp_path / "onset.txt", onset)
    want = cli_frames(morphcl_exe, tmp_path, "differential", tmp_path / "a.obj", tmp_path / "b.obj", "-n", 17,
                      "--onset", tmp_path / "onset.txt", "--duration", 0.4)
    assert_same_frames(want, lambda out: morphcl.differential(va, vb, segments, 17, onset=onset, duration=0.4,
                                                              out=out))
    # Written as OBJ frames, each file is the skeleton again.
    paths = morphcl.write_frames(tmp_path / "s.obj", want, segments)
    assert len(paths) == 17
    v, e = morphcl.read_shape(paths[8])
    np.testing.assert_array_equal(e, segments)
    np.testing.assert_allclose(v, want[8], rtol=0, atol=1e-15)
    # What needs triangles says so.
    with pytest.raises(morphcl.InputError, match="skeleton"):
        morphcl.arap(va, vb, segments, 3)
