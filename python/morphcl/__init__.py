"""morphcl: in-between frames of corresponding shapes on OpenCL devices, checked against an Eigen reference.

Shapes are numpy arrays whose rows correspond: ``V`` of shape ``(V, dim)`` (``dim`` 3 for meshes, 2 for polygons)
and, for meshes, ``F`` of shape ``(F, 3)`` with 0-based vertex indices. Every method returns the frames as one array
of shape ``(frames, V, dim)``: float32 on a device in float32 (the default), float64 in float64 or on
``device="reference"`` (the Eigen path, double). Frame ``k`` of a run of ``n`` has ``t = k / (n - 1)``. (The solving
methods, ``differential`` and ``arap``, place their frames on the host in double even in float32: a float32 result
holds them rounded, a float64 ``out=`` unrounded, as the command line's NPY does.)

Arguments every method takes (keywords):

- ``device``: ``None`` (``$MORPHCL_DEVICE``, else the first GPU, else the first CPU device), ``"P:D"``, ``"cpu"``,
  ``"gpu"``, a part of a device's name, or ``"reference"``: as the command line's ``--device``.
- ``precision``: ``"float32"`` or ``"float64"`` (also ``numpy.float32`` / ``numpy.float64``).
- ``frames``: the frames of the run to make (0-based, any order), by default all ``n``; the result has one frame
  per entry, each the same as in the whole run.
- ``out``: a C-contiguous, writeable float32 or float64 array of shape ``(frames, V, dim)`` to fill instead of a
  new one (returned).
- ``check``: also compare every frame with the reference; returns ``(frames, report)``, the report a dict with
  ``passed``, ``tolerance``, ``max_abs_error``, ``max_rel_error`` and where the largest error is.

Each method has a streaming twin, ``<method>_blocks``, for runs that do not fit in memory: an iterator of
``(first, block)``, ``block`` a read-only ``(count, V, dim)`` view of frames ``first .. first + count - 1`` that is
valid until the next step of the iterator (copy it to keep it).

Errors are exceptions: :class:`InputError` (a ``ValueError``) for bad arguments and inputs,
:class:`InputFileError` and :class:`OutputError` (``OSError``) for files, :class:`DeviceError` for a missing
device or precision, :class:`SolverError` for a solve that fails; each has the command line's ``exit_code``.
"""

import numbers as _numbers
import os as _os

import numpy as _np

from . import _morphcl
from ._morphcl import __version__  # noqa: F401
from ._morphcl import (  # noqa: F401  (the exception classes are the API)
    BlockStream,
    DeviceError,
    Error,
    InputError,
    InputFileError,
    OutputError,
    SolverError,
)

__all__ = [
    "devices", "read_shape", "write_frames", "normals", "icosphere", "bumpy_sphere", "bent_arm", "twisting_bar",
    "linear", "affine", "intrinsic", "differential", "arap",
    "linear_blocks", "affine_blocks", "intrinsic_blocks", "differential_blocks", "arap_blocks",
    "Error", "InputError", "InputFileError", "OutputError", "DeviceError", "SolverError", "BlockStream",
]


# ---- argument checks: every message names the argument --------------------------------------------------------------

def _usage(message):
    e = InputError(message)
    e.exit_code = 64
    return e


def _data(message):
    e = InputError(message)
    e.exit_code = 65
    return e


def _describe(a):
    return f"shape {a.shape} {a.dtype}"


def _real(name, value):
    a = _np.asarray(value)
    if a.dtype.kind not in "fiu":
        raise _usage(f"{name}: expected real numbers, got {_describe(a)}")
    return a


def _points(name, value, dims=(2, 3)):
    """(V, dim) of any real dtype and stride -> C-contiguous float64 (one conversion)."""
    a = _real(name, value)
    if a.ndim != 2 or a.shape[1] not in dims or a.shape[0] == 0:
        want = " or ".join(f"(V, {d})" for d in dims)
        raise _usage(f"{name}: expected an array of shape {want} with V >= 1, got {_describe(a)}")
    return _np.ascontiguousarray(a, dtype=_np.float64)


def _per_vertex(name, value, n_vertices):
    a = _real(name, value)
    if a.shape != (n_vertices,):
        raise _usage(f"{name}: expected an array of shape ({n_vertices},), one value per vertex, got {_describe(a)}")
    return _np.ascontiguousarray(a, dtype=_np.float64)


def _indices(name, value, bound, what):
    a = _np.asarray(value)
    if a.size == 0:
        return _np.zeros(a.shape, dtype=_np.int32)
    if a.dtype.kind not in "iu":
        raise _usage(f"{name}: expected integer {what}, got {_describe(a)}")
    low, high = int(a.min()), int(a.max())
    if low < 0 or high >= bound:
        bad = low if low < 0 else high
        raise _usage(f"{name}: {what} {bad} is out of range: expected 0 <= index < {bound}")
    return _np.ascontiguousarray(a, dtype=_np.int32)


def _faces(name, value, n_vertices, required=True):
    if value is None:
        if required:
            raise _usage(f"{name}: expected an array of shape (F, 3) of vertex indices, (E, 2) segments of a "
                         "skeleton or (T, 4) tetrahedra, got None")
        return None
    a = _np.asarray(value)
    if a.ndim != 2 or a.shape[1] not in (2, 3, 4):
        raise _usage(f"{name}: expected an array of shape (F, 3) of vertex indices, (E, 2) segments of a "
                     f"skeleton or (T, 4) tetrahedra, got {_describe(a)}")
    return _indices(name, a, n_vertices, "vertex index")


def _count(name, value, minimum=1):
    if isinstance(value, bool) or not isinstance(value, _numbers.Integral) or value < minimum:
        raise _usage(f"{name}: expected a whole number >= {minimum}, got {value!r}")
    if value > 100_000_000:
        raise _usage(f"{name}: expected at most 100000000, got {value!r}")
    return int(value)


def _whole(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, _numbers.Integral) or not low <= value <= high:
        raise _usage(f"{name}: expected a whole number in [{low}, {high}], got {value!r}")
    return int(value)


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, _numbers.Real) or not (0 < float(value) < float("inf")):
        raise _usage(f"{name}: expected a finite number > 0, got {value!r}")
    return float(value)


def _choice(name, value, choices):
    if value not in choices:
        raise _usage(f"{name}: expected one of {', '.join(repr(c) for c in choices)}, got {value!r}")
    return value


def _selection(frames, n):
    if frames is None:
        return list(range(n))
    a = _np.asarray(frames)
    if a.ndim != 1 or a.size == 0:
        raise _usage(f"frames: expected a non-empty sequence of frame indices, got {_describe(a)}")
    return [int(f) for f in _indices("frames", a, n, "frame")]


def _precision(value):
    if isinstance(value, str):
        return _choice("precision", value, ("float32", "float64", "float", "double"))
    try:
        name = _np.dtype(value).name
    except TypeError:
        name = None
    if name not in ("float32", "float64"):
        raise _usage(f"precision: expected 'float32' or 'float64', got {value!r}")
    return name


def _device(value):
    if value is None:
        return ""
    if not isinstance(value, str):
        raise _usage(f"device: expected a string such as 'cpu', 'gpu', '0:1' or 'reference', got {value!r}")
    return value


def _anchor(value, n_vertices):
    """None / 'centroid' -> -1; a vertex K (int or 'vertex:K') -> K."""
    if value is None or value == "centroid":
        return -1
    if isinstance(value, str) and value.startswith("vertex:") and value[7:].isdigit():
        value = int(value[7:])
    if isinstance(value, bool) or not isinstance(value, _numbers.Integral):
        raise _usage(f"anchor: expected 'centroid', a vertex index or 'vertex:K', got {value!r}")
    if not 0 <= value < n_vertices:
        raise _usage(f"anchor: vertex {value} is out of range: expected 0 <= K < {n_vertices}")
    return int(value)


def _range_check(name, points, device, precision):
    """float32 on a device holds coordinates up to about 3.4e38; refuse larger ones before any work."""
    if _morphcl.makes_float64(device, precision) or points.size == 0:
        return
    largest = float(_np.finfo(_np.float32).max)
    if -largest <= points.min() and points.max() <= largest:  # two reductions, no temporary array
        return
    k = int(_np.argmax(_np.abs(points)))
    value = points.flat[k]
    if abs(value) > _np.finfo(_np.float32).max:
        raise _data(f"{name}: vertex {k // points.shape[1]} has the coordinate {value:.6g}, beyond the range "
                         f"of float32 (about 3.4e38): use precision='float64'")


def _output(out, count, n_vertices, dim, device, precision):
    shape = (count, n_vertices, dim)
    if out is None:
        dtype = _np.float64 if _morphcl.makes_float64(device, precision) else _np.float32
        return _np.empty(shape, dtype=dtype)
    if not isinstance(out, _np.ndarray):
        raise _usage(f"out: expected a numpy array of shape {shape}, got {type(out).__name__}")
    if out.shape != shape or out.dtype not in (_np.float32, _np.float64):
        raise _usage(f"out: expected a float32 or float64 array of shape {shape}, got {_describe(out)}")
    if not out.flags.c_contiguous or not out.flags.writeable:
        raise _usage("out: expected a C-contiguous, writeable array (frames are copied into it without a copy of "
                     "their own)")
    return out


class _Common:
    """The arguments every method shares, checked."""

    def __init__(self, device, precision, frames, n):
        self.device = _device(device)
        self.precision = _precision(precision)
        self.frames = _selection(frames, n)

    def run(self, call, n_vertices, dim, out, check, stream):
        if stream:
            return call(_morphcl.Run(self.device, self.precision, None, False))
        target = _output(out, len(self.frames), n_vertices, dim, self.device, self.precision)
        report = call(_morphcl.Run(self.device, self.precision, target, bool(check)))
        return (target, report) if check else target


# ---- devices and files ----------------------------------------------------------------------------------------------

def devices():
    """Every OpenCL device: a list of dicts with ``index`` ("P:D", what ``device=`` takes), ``platform``, ``name``,
    ``type`` ("gpu", "cpu", ...), ``compute_units``, ``global_mem_bytes``, ``max_alloc_bytes`` and ``fp64``.
    Raises DeviceError (saying how to install a driver) when there is no OpenCL platform."""
    return _morphcl.devices()


def read_shape(path):
    """Reads a mesh (.obj .off .ply), a skeleton (.obj of ``l`` lines), a tetrahedral mesh (.msh .mesh .node/.ele
    .vtu) or a 2-D polygon (.txt .xy).

    Returns ``(V, F)``: ``V`` float64 of shape ``(V, 3)`` (meshes, skeletons, volumes) or ``(V, 2)`` (polygons),
    ``F`` int32 of shape ``(F, 3)`` (0 rows for a polygon), ``(E, 2)`` segments for a skeleton, or ``(T, 4)``
    tetrahedra. Raises InputFileError for a missing file, InputError naming the file and
    line for a malformed one."""
    return _morphcl.read_shape(_os.fspath(path))


def write_frames(path, frames, faces=None, format=None, fps=24, normals=None, *, device=None):
    """Writes ``frames`` (``(frames, V, dim)`` float32 or float64; other real dtypes become float64) in any format
    the command line writes: ``.npy .pc2 .mdd .glb .usda`` single files, or ``.obj .ply .off .txt .svg .vtu .msh`` sequences
    (``anim.obj`` -> ``anim.0001.obj`` ..., a ``%04d`` pattern, or a folder), chosen by the extension or by
    ``format`` (e.g. ``"ply"``). ``faces``: ``(F, 3)`` vertex indices, needed by the mesh formats, a
    skeleton's ``(E, 2)`` segments (obj then writes ``l`` lines), or ``(T, 4)`` tetrahedra (for ``.vtu`` and
    ``.msh`` sequences); npy, pc2 and mdd take any. ``fps``: the
    animation formats' frame rate. ``normals``: per-frame vertex normals for obj, ply and glb, as the command line's
    ``--normals`` writes them: ``True`` computes them with :func:`normals` on ``device``, or a ``(frames, V, 3)``
    array gives them. Every file is written under a temporary name and renamed once complete.
    Returns the paths written."""
    a = _real("frames", frames)
    if a.ndim != 3 or a.shape[0] == 0 or a.shape[1] == 0 or a.shape[2] not in (2, 3):
        raise _usage(f"frames: expected an array of shape (frames, V, 2) or (frames, V, 3), got {_describe(a)}")
    dtype = a.dtype if a.dtype in (_np.float32, _np.float64) else _np.float64
    a = _np.ascontiguousarray(a, dtype=dtype)
    f = _faces("faces", faces, a.shape[1], required=False)
    if f is None:
        f = _np.zeros((0, 3), dtype=_np.int32)
    if format is not None and not isinstance(format, str):
        raise _usage(f"format: expected a format name such as 'npy' or 'obj', got {format!r}")
    n = None
    if normals is True:
        n = _normals(a, faces, device, "float32" if dtype == _np.float32 else "float64")
    elif normals is not None and normals is not False:
        n = _real("normals", normals)
        if n.shape != a.shape or a.shape[2] != 3:
            raise _usage(f"normals: expected an array of the frames' shape {a.shape} (3-D), got {_describe(n)}")
        n = _np.ascontiguousarray(n, dtype=dtype)
    return _morphcl.write_frames(_os.fspath(path), a, f, format or "", _positive("fps", fps), n)


def _normals(frames, faces, device, precision):
    if frames.ndim != 3 or frames.shape[0] == 0 or frames.shape[1] == 0 or frames.shape[2] != 3:
        raise _usage(f"frames: expected an array of shape (frames, V, 3), got {_describe(frames)}")
    f = _faces("faces", faces, frames.shape[1])
    if f.shape[1] != 3:
        raise _usage(f"faces: vertex normals need (F, 3) triangles, got {_describe(f)}")
    return _morphcl.normals(frames, f, _device(device), _precision(precision))


def normals(frames, faces, *, device=None, precision="float32"):
    """Area-weighted vertex normals of every frame, as the command line's ``--normals``: n_i = normalize(sum over
    the faces (a, b, c) around vertex i of (p_b - p_a) x (p_c - p_a)), zero for a vertex without faces.

    ``frames``: ``(frames, V, 3)`` positions; ``faces``: ``(F, 3)`` vertex indices. Computed on ``device`` in
    ``precision``; returns a new ``(frames, V, 3)`` array, float32 in float32 on a device, else float64."""
    a = _real("frames", frames)
    dtype = _np.float64 if _morphcl.makes_float64(_device(device), _precision(precision)) else _np.float32
    return _normals(_np.ascontiguousarray(a, dtype=dtype), faces, device, precision)


def icosphere(subdivisions):
    """The unit icosphere, an icosahedron split ``subdivisions`` times: ``(V, F)`` with 10 * 4**s + 2 vertices."""
    return _morphcl.icosphere(_whole("subdivisions", subdivisions, 0, 9))


def bumpy_sphere(subdivisions, angle=0.5):
    """A corresponding copy of ``icosphere(subdivisions)``, bumped, stretched and turned by ``angle`` radians about
    z: ``(V, F)``."""
    return _morphcl.bumpy_sphere(_whole("subdivisions", subdivisions, 0, 9), float(angle))


def twisting_bar(twist, nx=24, ny=4, nz=4):
    """A tetrahedral bar of length 6 along x with a unit square cross-section, ``nx`` by ``ny`` by ``nz`` cubes of 6
    tetrahedra each, its cross-section at x turned about the x axis by ``twist * x / 6`` radians: ``(V, T)`` with
    ``T`` of shape ``(6 nx ny nz, 4)``. Bars of any twist with the same cubes correspond."""
    return _morphcl.twisting_bar(float(twist), _whole("nx", nx, 1, 10_000), _whole("ny", ny, 1, 10_000),
                                 _whole("nz", nz, 1, 10_000))


def bent_arm(bend, segments=32):
    """The closed outline of an arm bent at its middle by ``bend`` radians: ``(2 (segments + 1), 2)`` float64.
    Arms of any bend with the same ``segments`` correspond."""
    return _morphcl.bent_arm(float(bend), _whole("segments", segments, 1, 10_000_000))


# ---- the methods ----------------------------------------------------------------------------------------------------

def _linear(shapes, n, weights, mask, device, precision, frames, out, check, stream):
    if isinstance(shapes, _np.ndarray) and shapes.ndim == 3:
        stack = [shapes[k] for k in range(shapes.shape[0])]
    else:
        stack = list(shapes)
    if len(stack) < 2:
        raise _usage(f"shapes: expected at least 2 corresponding shapes, got {len(stack)}")
    stack = [_points(f"shapes[{k}]", s) for k, s in enumerate(stack)]
    for k, s in enumerate(stack[1:], 1):
        if s.shape != stack[0].shape:
            raise _data(f"shapes[{k}]: has shape {s.shape} but shapes[0] has {stack[0].shape}: corresponding "
                             "shapes have the same vertices")
    V, dim = stack[0].shape
    if weights is not None:
        if n is not None:
            raise _usage("give either n or weights, not both")
        w = _real("weights", weights)
        if w.ndim != 2 or w.shape[1] != len(stack) or w.shape[0] == 0:
            raise _usage(f"weights: expected an array of shape (frames, {len(stack)}), one column per shape, "
                         f"got {_describe(w)}")
        w = _np.ascontiguousarray(w, dtype=_np.float64)
    else:
        if len(stack) != 2:
            raise _usage(f"blending {len(stack)} shapes needs weights (one row per frame, one column per shape)")
        n = _count("n", n)
        t = _np.arange(n, dtype=_np.float64) / (n - 1) if n > 1 else _np.zeros(1)
        w = _np.ascontiguousarray(_np.stack([1 - t, t], axis=1))
    common = _Common(device, precision, frames, w.shape[0])
    m = None if mask is None else _per_vertex("mask", mask, V)
    for k, s in enumerate(stack):
        _range_check(f"shapes[{k}]", s, common.device, common.precision)
    allv = _np.ascontiguousarray(_np.stack(stack))
    return common.run(lambda run: _morphcl.linear(allv, w, m, common.frames, run), V, dim, out, check, stream)


def linear(shapes, n=None, weights=None, mask=None, *, device=None, precision="float32", frames=None, out=None,
           check=False):
    """The n-way linear blend (eq. 4.1): frame f = sum_k weights[f, k] shapes[k].

    shapes   k >= 2 corresponding shapes, each ``(V, dim)`` (a list, or one ``(k, V, dim)`` array)
    n        frames of a two-shape blend, weights ``(1 - t, t)`` with ``t = f / (n - 1)``
    weights  ``(frames, k)``: one row per frame, one column per shape (instead of n)
    mask     ``(V,)`` per-vertex transition factors in [0, 1]: vertex i blends between shapes[0] and the frame by
             mask[i]
    Returns ``(frames, V, dim)`` (see the module's docstring for device, precision, frames, out and check)."""
    return _linear(shapes, n, weights, mask, device, precision, frames, out, check, False)


def linear_blocks(shapes, n=None, weights=None, mask=None, *, device=None, precision="float32", frames=None):
    """linear(), as an iterator of ``(first, block)``: ``block`` a read-only ``(count, V, dim)`` view, valid until
    the next step."""
    return _linear(shapes, n, weights, mask, device, precision, frames, None, False, True)


def _affine(a, b, n, decomposition, fit, reflections, turns, device, precision, frames, out, check, stream):
    a = _points("a", a)
    b = _points("b", b)
    if b.shape != a.shape:
        raise _data(f"b: has shape {b.shape} but a has {a.shape}: corresponding shapes have the same vertices")
    n = _count("n", n)
    _choice("decomposition", decomposition, ("polar", "svd", "linear"))
    _choice("fit", fit, ("svd", "normal"))
    _choice("reflections", reflections, ("refuse", "flip"))
    turns = _whole("turns", turns, -1000, 1000)
    common = _Common(device, precision, frames, n)
    _range_check("a", a, common.device, common.precision)
    _range_check("b", b, common.device, common.precision)
    return common.run(
        lambda run: _morphcl.affine(a, b, n, decomposition, fit, reflections, turns, common.frames, run),
        a.shape[0], a.shape[1], out, check, stream)


def affine(a, b, n, *, decomposition="polar", fit="svd", reflections="refuse", turns=0, device=None,
           precision="float32", frames=None, out=None, check=False):
    """Orientation-aware interpolation (eq. 4.5): the least-squares affine map A from a to b, A = R S, applied as
    A(t) = R^t ((1 - t) I + t S) with the centroid moving linearly and the residual blended in.

    a, b           ``(V, dim)`` corresponding shapes (dim 2 or 3)
    n              frames, ``t = f / (n - 1)``
    decomposition  "polar" (eq. 4.5), "svd" or "linear"
    fit            "svd" (flat and collinear shapes too) or "normal"
    reflections    "refuse" mirror images, or "flip" the smallest singular direction
    turns          extra full turns of the rotation
    Returns ``(frames, V, dim)``."""
    return _affine(a, b, n, decomposition, fit, reflections, turns, device, precision, frames, out, check, False)


def affine_blocks(a, b, n, *, decomposition="polar", fit="svd", reflections="refuse", turns=0, device=None,
                  precision="float32", frames=None):
    """affine(), as an iterator of ``(first, block)`` views valid until the next step."""
    return _affine(a, b, n, decomposition, fit, reflections, turns, device, precision, frames, None, False, True)


def _intrinsic(p, q, n, anchor, open, device, precision, frames, out, check, stream):
    p = _points("p", p, dims=(2,))
    q = _points("q", q, dims=(2,))
    if q.shape != p.shape:
        raise _data(f"q: has shape {q.shape} but p has {p.shape}: corresponding polygons have the same vertices")
    if not isinstance(open, bool):
        raise _usage(f"open: expected True or False, got {open!r}")
    n = _count("n", n)
    k = _anchor(anchor, p.shape[0])
    common = _Common(device, precision, frames, n)
    _range_check("p", p, common.device, common.precision)
    _range_check("q", q, common.device, common.precision)
    return common.run(lambda run: _morphcl.intrinsic(p, q, n, k, open, common.frames, run), p.shape[0], 2, out,
                      check, stream)


def intrinsic(p, q, n, *, anchor="centroid", open=False, device=None, precision="float32", frames=None, out=None,
              check=False):
    """Intrinsic interpolation of closed 2-D polygons (section 4.2): edge lengths and headings interpolated, the
    polygon closed by the smallest weighted change of its lengths (Lagrange multipliers, eq. 4.15).

    p, q    ``(V, 2)`` corresponding simple polygons of the same orientation, V >= 3 (the last vertex joins the
            first); with ``open=True``, open polylines of V >= 2 vertices (no closing edge, nothing to close,
            crossings allowed)
    n       frames
    anchor  "centroid" (the vertex centroid moves linearly) or a vertex index K (vertex K moves linearly)
    Returns ``(frames, V, 2)``."""
    return _intrinsic(p, q, n, anchor, open, device, precision, frames, out, check, False)


def intrinsic_blocks(p, q, n, *, anchor="centroid", open=False, device=None, precision="float32", frames=None):
    """intrinsic(), as an iterator of ``(first, block)`` views valid until the next step."""
    return _intrinsic(p, q, n, anchor, open, device, precision, frames, None, False, True)


_WARM = ("bisection", "projection", "neighbours", "linear", "zero")


def _differential(a, b, faces, n, mask, onset, duration, anchors, solve, laplacian, per_frame, warm_start,
                  preconditioner, tolerance, max_iterations, allow_unconverged, device, precision, frames, out, check,
                  stream):
    a = _points("a", a)
    b = _points("b", b)
    if b.shape != a.shape:
        raise _data(f"b: has shape {b.shape} but a has {a.shape}: corresponding shapes have the same vertices")
    V, dim = a.shape
    f = _faces("faces", faces, V, required=dim == 3)
    n = _count("n", n)
    if (mask is None) == (onset is None):
        raise _usage("give one transition state: mask=, or onset= with duration=")
    args = _morphcl.DifferentialArgs()
    if mask is not None:
        args.mask = _per_vertex("mask", mask, V)
    else:
        args.onset = _per_vertex("onset", onset, V)
        args.duration = _positive("duration", duration)
    if anchors is not None:
        args.anchors = [int(k) for k in _indices("anchors", _np.asarray(anchors).reshape(-1), V, "vertex")]
    args.solve = _choice("solve", solve, ("dirichlet", "least-squares"))
    args.laplacian = _choice("laplacian", laplacian, ("uniform", "cotangent"))
    args.per_frame = bool(per_frame)
    args.warm_start = _choice("warm_start", warm_start, _WARM)
    args.preconditioner = _choice("preconditioner", preconditioner, ("amg", "jacobi"))
    args.tolerance = 0.0 if tolerance is None else _positive("tolerance", tolerance)
    args.max_iterations = 0 if max_iterations is None else _whole("max_iterations", max_iterations, 1, 10**9)
    args.allow_unconverged = bool(allow_unconverged)
    common = _Common(device, precision, frames, n)
    _range_check("a", a, common.device, common.precision)
    _range_check("b", b, common.device, common.precision)
    return common.run(lambda run: _morphcl.differential(a, b, f, n, args, common.frames, run), V, dim, out, check,
                      stream)


def differential(a, b, faces, n, *, mask=None, onset=None, duration=0.25, anchors=None, solve="dirichlet",
                 laplacian="uniform", per_frame=False, warm_start="bisection", preconditioner="amg", tolerance=None,
                 max_iterations=None, allow_unconverged=False, device=None, precision="float32", frames=None,
                 out=None, check=False):
    """Local morphing in differential (Laplacian) coordinates (section 4.3): each vertex's differential coordinate
    goes from a's to b's by its own transition state, and every frame is reconstructed by a Poisson solve (the
    batched, AMG-preconditioned PCG on a device; Eigen's LDLT on the reference).

    a, b        ``(V, 3)`` meshes with ``faces`` ``(F, 3)``, ``(V, 3)`` skeletons with their ``(E, 2)`` segments
                (the Laplacian of the segment graph), or ``(V, 2)`` polygons with ``faces=None``
    n           frames
    mask        ``(V,)`` factors in [0, 1]: t_i = mask[i] t (one solve, then every frame by the blend kernel,
                unless per_frame)
    onset       ``(V,)`` start times: t_i = smoothstep((t - onset[i]) / duration)
    anchors     vertex indices fixed on their linear paths (default: every vertex that never moves)
    solve       "dirichlet" or "least-squares"; laplacian "uniform" or "cotangent"
    warm_start, preconditioner, tolerance, max_iterations, allow_unconverged: the device solver's, as on the
                command line
    Returns ``(frames, V, dim)``."""
    return _differential(a, b, faces, n, mask, onset, duration, anchors, solve, laplacian, per_frame, warm_start,
                         preconditioner, tolerance, max_iterations, allow_unconverged, device, precision, frames, out,
                         check, False)


def differential_blocks(a, b, faces, n, *, mask=None, onset=None, duration=0.25, anchors=None, solve="dirichlet",
                        laplacian="uniform", per_frame=False, warm_start="bisection", preconditioner="amg",
                        tolerance=None, max_iterations=None, allow_unconverged=False, device=None,
                        precision="float32", frames=None):
    """differential(), as an iterator of ``(first, block)`` views valid until the next step."""
    return _differential(a, b, faces, n, mask, onset, duration, anchors, solve, laplacian, per_frame, warm_start,
                         preconditioner, tolerance, max_iterations, allow_unconverged, device, precision, frames,
                         None, False, True)


def _arap(a, b, faces, n, seed_face, turns, anchor, warm_start, preconditioner, blocks, tolerance, device, precision,
          frames, out, check, stream):
    a = _points("a", a)
    b = _points("b", b)
    if b.shape != a.shape:
        raise _data(f"b: has shape {b.shape} but a has {a.shape}: corresponding shapes have the same vertices")
    V, dim = a.shape
    f = _faces("faces", faces, V)
    n = _count("n", n)
    seed = -1 if seed_face is None else _whole("seed_face", seed_face, 0, max(0, f.shape[0] - 1))
    turns = _whole("turns", turns, -1000, 1000)
    k = _anchor(anchor, V)
    _choice("warm_start", warm_start, ("projection", "neighbours", "linear"))
    _choice("preconditioner", preconditioner, ("amg", "jacobi"))
    _choice("blocks", blocks, ("auto", "host", "device"))
    tol = 0.0 if tolerance is None else _positive("tolerance", tolerance)
    common = _Common(device, precision, frames, n)
    _range_check("a", a, common.device, common.precision)
    _range_check("b", b, common.device, common.precision)
    return common.run(
        lambda run: _morphcl.arap(a, b, f, n, seed, turns, k, warm_start, preconditioner, blocks, tol, common.frames,
                                  run),
        V, dim, out, check, stream)


def arap(a, b, faces, n, *, seed_face=None, turns=0, anchor="centroid", warm_start="projection",
         preconditioner="amg", blocks="auto", tolerance=None, device=None, precision="float32", frames=None, out=None,
         check=False):
    """As-rigid-as-possible interpolation (Alexa, Cohen-Or and Levin 2000): every triangle's map split into a
    rotation and a stretch, interpolated apart with angles made consistent across neighbours, each frame the
    vertices whose triangle maps come closest (one sparse solve per frame, batched on the device).

    a, b       ``(V, 3)`` (or ``(V, 2)``) corresponding triangulations with ``faces`` ``(F, 3)``, or ``(V, 3)``
               tetrahedral meshes with their ``(T, 4)`` tetrahedra (each tetrahedron's own 3 by 3 map)
    n          frames
    seed_face  the triangle whose rotation seeds the propagation (default: the largest)
    turns      extra full turns of the seed's rotation
    anchor     "centroid" (every part's vertex centroid moves linearly) or a vertex index K
    warm_start, preconditioner, blocks, tolerance: the device solver's, as on the command line (blocks: where a
               pass's blocks stay between solves, "auto", "host" or "device")
    Returns ``(frames, V, dim)``."""
    return _arap(a, b, faces, n, seed_face, turns, anchor, warm_start, preconditioner, blocks, tolerance, device,
                 precision, frames, out, check, False)


def arap_blocks(a, b, faces, n, *, seed_face=None, turns=0, anchor="centroid", warm_start="projection",
                preconditioner="amg", blocks="auto", tolerance=None, device=None, precision="float32", frames=None):
    """arap(), as an iterator of ``(first, block)`` views valid until the next step."""
    return _arap(a, b, faces, n, seed_face, turns, anchor, warm_start, preconditioner, blocks, tolerance, device,
                 precision, frames, None, False, True)
