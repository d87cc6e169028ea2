"""The methods from Python against numpy references (linear, affine) and the library's Eigen reference (all), with
invariants: endpoints reproduce the inputs, a selection equals the whole run's frames, out= fills in place."""
import numpy as np
import pytest

import morphcl
from morphcl import _morphcl

TOL = _morphcl.tolerances()


def relative_error(got, want):
    """max |got - want| / max |want|: the normwise relative error the library's tolerances are stated in."""
    scale = np.max(np.abs(want))
    return np.max(np.abs(got.astype(np.float64) - want)) / (scale if scale > 0 else 1.0)


def linear_reference(shapes, weights, mask=None):
    """eq. 4.1, with a mask blending each vertex between shapes[0] and the frame."""
    S = np.asarray(shapes, dtype=np.float64)
    frames = np.einsum("fk,kvd->fvd", weights, S)
    if mask is not None:
        frames = S[0] + mask[None, :, None] * (frames - S[0])
    return frames


def rotation_power(R, t):
    """R^t the short way round: a 2-D angle, or a 3-D axis and angle (Rodrigues)."""
    if R.shape == (2, 2):
        a = t * np.arctan2(R[1, 0], R[0, 0])
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.eye(3)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * np.sin(angle))
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = t * angle
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def affine_reference(a, b, ts):
    """Least-squares A from the centred shapes, A = R S (polar, by the SVD), A(t) = R^t ((1 - t) I + t S), the
    centroid on its linear path and each vertex's residual e_i = b_i - (A (a_i - c0) + c1) blended in by t."""
    c0, c1 = a.mean(axis=0), b.mean(axis=0)
    X, Y = a - c0, b - c1
    A = np.linalg.lstsq(X, Y, rcond=None)[0].T
    U, sigma, Wt = np.linalg.svd(A)
    R, S = U @ Wt, Wt.T @ np.diag(sigma) @ Wt
    assert np.linalg.det(R) > 0
    residual = Y - X @ A.T
    dim = a.shape[1]
    frames = []
    for t in ts:
        At = rotation_power(R, t) @ ((1 - t) * np.eye(dim) + t * S)
        frames.append(X @ At.T + (1 - t) * c0 + t * c1 + t * residual)
    return np.array(frames)


def random_affine_pair(rng, n_vertices, dim):
    a = rng.normal(size=(n_vertices, dim))
    angle = rng.uniform(-2.5, 2.5)
    if dim == 2:
        R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    else:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = rotation_power(np.eye(3), 0)  # identity, then Rodrigues for the random axis
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    S = np.diag(rng.uniform(0.5, 2.0, size=dim))
    b = a @ (R @ S).T + rng.normal(size=dim) + 0.01 * rng.normal(size=(n_vertices, dim))
    return a, b


@pytest.mark.parametrize("n_vertices", [1, 7, 93, 100_003])
@pytest.mark.parametrize("n_frames", [1, 3, 17])
def test_linear_matches_numpy_on_the_device_and_the_reference(rng, n_vertices, n_frames):
    a, b = rng.normal(size=(n_vertices, 3)), rng.normal(size=(n_vertices, 3))
    t = np.arange(n_frames) / (n_frames - 1) if n_frames > 1 else np.zeros(1)
    want = linear_reference([a, b], np.stack([1 - t, t], axis=1))
    got = morphcl.linear([a, b], n_frames)
    assert got.shape == (n_frames, n_vertices, 3) and got.dtype == np.float32
    assert relative_error(got, want) <= TOL["float32"]
    ref = morphcl.linear([a, b], n_frames, device="reference")
    assert ref.dtype == np.float64
    assert relative_error(ref, want) <= TOL["float64"]
    # t = 0 is the source exactly; the last frame is the target to rounding.
    np.testing.assert_array_equal(ref[0], a)
    if n_frames > 1:
        assert relative_error(ref[-1], b) <= TOL["float64"]


def test_linear_with_weights_and_a_mask_matches_numpy(rng):
    shapes = rng.normal(size=(4, 93, 2))
    weights = rng.uniform(-0.5, 1.5, size=(17, 4))
    mask = rng.uniform(0, 1, size=93)
    mask[:10] = 0  # these vertices stay where shapes[0] has them
    got = morphcl.linear(shapes, weights=weights, mask=mask, precision="float64")
    want = linear_reference(shapes, weights, mask)
    assert got.dtype == np.float64
    assert relative_error(got, want) <= TOL["float64"]
    np.testing.assert_array_equal(got[:, :10], np.broadcast_to(shapes[0, :10], (17, 10, 2)))


@pytest.mark.parametrize("n_vertices", [7, 93, 100_003])
@pytest.mark.parametrize("dim", [2, 3])
def test_affine_matches_numpy_and_reproduces_its_endpoints(rng, n_vertices, dim):
    a, b = random_affine_pair(rng, n_vertices, dim)
    n_frames = 17
    want = affine_reference(a, b, np.arange(n_frames) / (n_frames - 1))
    ref = morphcl.affine(a, b, n_frames, device="reference")
    assert relative_error(ref, want) <= 1e-10  # two double computations of the same formula
    got = morphcl.affine(a, b, n_frames)
    assert relative_error(got, want) <= TOL["float32"]
    assert relative_error(ref[0], a) <= TOL["float64"] and relative_error(ref[-1], b) <= TOL["float64"]


def test_affine_frames_of_three_and_one(rng):
    a, b = random_affine_pair(rng, 93, 3)
    three = morphcl.affine(a, b, 3, precision="float64")
    assert relative_error(three, affine_reference(a, b, [0, 0.5, 1])) <= 1e-10
    one = morphcl.affine(a, b, 1, precision="float64")
    assert one.shape == (1, 93, 3) and relative_error(one[0], a) <= TOL["float64"]


def test_a_selection_is_the_same_frames_as_the_whole_run(rng, spheres):
    a, b, faces = spheres
    whole = morphcl.arap(a, b, faces, 17)
    picked = morphcl.arap(a, b, faces, 17, frames=[16, 3, 4, 0])
    # ARAP solves each frame to a relative residual, from a warm start that depends on the frames solved with it.
    assert relative_error(picked, whole[[16, 3, 4, 0]]) <= TOL["solved_float32"]
    lin = morphcl.linear([a, b], 17, frames=[5, 2])
    np.testing.assert_array_equal(lin, morphcl.linear([a, b], 17)[[5, 2]])


def test_out_is_filled_in_place_in_either_precision(rng):
    a, b = random_affine_pair(rng, 93, 3)
    for dtype in (np.float32, np.float64):
        out = np.full((17, 93, 3), np.nan, dtype=dtype)
        result = morphcl.affine(a, b, 17, out=out)
        assert result is out
        np.testing.assert_array_equal(out, morphcl.affine(a, b, 17).astype(dtype))


def test_any_real_dtype_and_stride_gives_the_same_frames(rng):
    a = rng.normal(size=(3, 93)).T  # a transposed view: not C-contiguous
    b = rng.normal(size=(93, 3)).astype(np.float16)
    base = morphcl.linear([np.ascontiguousarray(a), b.astype(np.float64)], 3)
    np.testing.assert_array_equal(morphcl.linear([a, b], 3), base)
    ints = rng.integers(-5, 5, size=(2, 93, 3))
    np.testing.assert_array_equal(morphcl.linear(ints, 3), morphcl.linear(ints.astype(np.float64), 3))


def test_check_returns_the_device_against_reference_report(rng, spheres):
    a, b, faces = spheres
    frames, report = morphcl.affine(a, b, 7, check=True)
    assert frames.shape == (7, len(a), 3)
    assert report["passed"] and report["tolerance"] == TOL["float32"]
    assert report["compared"] == 7 * len(a) * 3 and 0 <= report["max_rel_error"] <= TOL["float32"]
    frames, report = morphcl.arap(a, b, faces, 3, check=True)
    assert report["passed"] and report["tolerance"] == TOL["solved_float32"]
    frames, report = morphcl.differential(a, b, faces, 3, onset=np.linspace(0, 0.5, len(a)), check=True)
    assert report["passed"] and report["max_rel_error"] <= TOL["solved_float32"]


def test_intrinsic_reproduces_its_endpoints_and_moves_the_centroid_linearly():
    p, q = morphcl.bent_arm(0.0), morphcl.bent_arm(1.5)
    frames = morphcl.intrinsic(p, q, 9, precision="float64")
    assert relative_error(frames[0], p) <= 1e-12 and relative_error(frames[-1], q) <= 1e-9
    for k, f in enumerate(frames):
        t = k / 8
        want = (1 - t) * p.mean(axis=0) + t * q.mean(axis=0)
        assert np.max(np.abs(f.mean(axis=0) - want)) <= 1e-12
    # anchor=K: vertex K moves on the straight line instead.
    frames = morphcl.intrinsic(p, q, 9, anchor=5, precision="float64")
    for k, f in enumerate(frames):
        t = k / 8
        assert np.max(np.abs(f[5] - ((1 - t) * p[5] + t * q[5]))) <= 1e-12
    device = morphcl.intrinsic(p, q, 9, anchor=5)
    assert relative_error(device, frames) <= TOL["float32"]


def test_differential_with_a_mask_keeps_unmasked_vertices_fixed(spheres):
    a, b, faces = spheres
    mask = (a[:, 2] > 0.3).astype(np.float64)
    frames = morphcl.differential(a, b, faces, 5, mask=mask, precision="float64")
    fixed = mask == 0
    assert fixed.sum() > 100
    # The default anchors are the vertices that never move: they stay exactly on a.
    np.testing.assert_array_equal(frames[:, fixed], np.broadcast_to(a[fixed], (5, fixed.sum(), 3)))
    ref = morphcl.differential(a, b, faces, 5, mask=mask, device="reference")
    assert relative_error(frames, ref) <= TOL["solved_float64"]


def test_devices_lists_at_least_the_cpu_device():
    found = morphcl.devices()
    assert found and all({"index", "name", "type", "fp64"} <= set(d) for d in found)
    assert morphcl.__version__.count(".") == 2


def tet_volumes(v, tets):
    """Signed volumes det[b - a, c - a, d - a] / 6 of the tetrahedra, in numpy."""
    a, b, c, d = (v[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6


def test_arap_of_a_tetrahedral_bar_keeps_every_volume_and_matches_the_reference():
    a, tets = morphcl.twisting_bar(0.0, 12, 3, 3)
    b, same = morphcl.twisting_bar(np.pi, 12, 3, 3)
    np.testing.assert_array_equal(tets, same)
    assert tets.shape == (6 * 12 * 3 * 3, 4) and tets.dtype == np.int32
    v0 = tet_volumes(a, tets)
    assert v0.min() > 0 and abs(v0.sum() - 6) <= 1e-12
    frames, report = morphcl.arap(a, b, tets, 9, check=True)
    assert report["passed"] and report["max_rel_error"] <= TOL["solved_float32"]
    ratios = np.array([tet_volumes(f.astype(np.float64), tets) / v0 for f in frames])
    # The same bound as the library's reference test of the 180 degree twist; linear collapses the far end.
    assert 0.88 <= ratios.min() and ratios.max() <= 1.05
    linear = morphcl.linear([a, b], 9, precision="float64")
    assert (tet_volumes(linear[4], tets) / v0).min() < 0.05
    # Differential on the tetrahedra's edge graph, against the reference.
    frames, report = morphcl.differential(a, b, tets, 5, onset=a[:, 0] / 10, duration=0.4, check=True)
    assert report["passed"]


def test_intrinsic_of_an_open_polyline_keeps_every_edge_and_crosses_itself_freely(rng):
    n = 93
    steps = np.cumsum(rng.uniform(-1, 1, size=(2, n - 1)), axis=1)
    p = np.vstack([np.zeros((1, 2)), np.cumsum(0.1 * np.stack([np.cos(steps[0]), np.sin(steps[0])], 1), axis=0)])
    q = np.vstack([np.ones((1, 2)), 1 + np.cumsum(0.1 * np.stack([np.cos(steps[1]), np.sin(steps[1])], 1), axis=0)])
    frames = morphcl.intrinsic(p, q, 17, open=True, precision="float64")
    assert relative_error(frames[0], p) <= 1e-12 and relative_error(frames[-1], q) <= 1e-12
    lengths = np.linalg.norm(np.diff(frames, axis=1), axis=2)
    np.testing.assert_allclose(lengths, 0.1, rtol=1e-12)  # both ends have edges of 0.1: so has every frame
    device = morphcl.intrinsic(p, q, 17, open=True)
    assert relative_error(device, frames) <= TOL["float32"]
    with pytest.raises(morphcl.InputError, match="open: expected True or False"):
        morphcl.intrinsic(p, q, 3, open="yes")


def normals_reference(frames, faces):
    """Area-weighted vertex normals: each face's (p_b - p_a) x (p_c - p_a) summed at its corners, normalised."""
    out = np.zeros_like(frames, dtype=np.float64)
    for k, p in enumerate(np.asarray(frames, dtype=np.float64)):
        cross = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
        s = np.zeros_like(p)
        for c in range(3):
            np.add.at(s, faces[:, c], cross)
        length = np.linalg.norm(s, axis=1, keepdims=True)
        out[k] = np.divide(s, length, out=np.zeros_like(s), where=length > 0)
    return out


@pytest.mark.parametrize("n_vertices", [1, 7, 93, 100_003])
@pytest.mark.parametrize("n_frames", [1, 3, 17])
def test_normals_match_numpy_on_the_device_and_the_reference(rng, n_vertices, n_frames):
    # A jittered grid with random heights (every face faces +z) and the vertices past the grid left without faces.
    side = int(np.sqrt(n_vertices))
    V = rng.uniform(-5, 5, size=(n_vertices, 3))
    y, x = np.divmod(np.arange(side * side), side)
    V[:side * side] = np.stack([x + rng.uniform(-0.3, 0.3, side * side), y + rng.uniform(-0.3, 0.3, side * side),
                                rng.uniform(-0.4, 0.4, side * side)], axis=1)
    i = np.arange(side * side).reshape(side, side)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32).reshape(-1, 3)
    frames = np.stack([V * (1 + 0.1 * k) + k for k in range(n_frames)])
    want = normals_reference(frames, faces)
    got = morphcl.normals(frames, faces)
    assert got.dtype == np.float32 and got.shape == frames.shape
    # In float32 the positions are rounded first (an ulp of 333 is 3e-5 of a unit edge): against their normals.
    assert np.max(np.abs(got - normals_reference(frames.astype(np.float32), faces))) <= 1e-5
    exact = morphcl.normals(frames, faces, device="reference")
    assert exact.dtype == np.float64
    assert np.max(np.abs(exact - want)) <= 1e-12
    # Unit where a vertex has faces, zero where it has none.
    used = np.zeros(n_vertices, dtype=bool)
    used[faces.ravel()] = True
    np.testing.assert_allclose(np.linalg.norm(exact[:, used], axis=2), 1.0, atol=1e-12)
    assert not exact[:, ~used].any()
