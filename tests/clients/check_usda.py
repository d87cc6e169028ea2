"""A USDA file of morphcl as usd-core reads it: no validator reports anything, the layer's linear unit is authored,
and at every time code 1..N the points equal frame k of the NPY file (float rounding) and the extent bounds them.

usage: python3 check_usda.py FRAMES.usda FRAMES.npy
"""
import sys

import numpy
from pxr import Usd, UsdGeom, UsdValidation

usda, npy = sys.argv[1], sys.argv[2]
frames = numpy.load(npy)
stage = Usd.Stage.Open(usda)
validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
problems = UsdValidation.ValidationContext(validators).Validate(stage)
for problem in problems:
    print("validator:", problem.GetName(), problem.GetMessage())
assert not problems, "%d validator reports" % len(problems)
assert UsdGeom.StageHasAuthoredMetersPerUnit(stage), "no metersPerUnit"
assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
mesh = UsdGeom.Mesh(stage.GetDefaultPrim())
assert mesh, "the default prim is not a Mesh"
codes = mesh.GetPointsAttr().GetTimeSamples()
assert codes == [float(k) for k in range(1, len(frames) + 1)], "time codes %s" % codes
assert mesh.GetExtentAttr().GetTimeSamples() == codes, "extent samples differ from points samples"
assert stage.GetStartTimeCode() == 1 and stage.GetEndTimeCode() == len(frames)
scale = float(numpy.abs(frames).max())
for k, code in enumerate(codes):
    points = numpy.array(mesh.GetPointsAttr().Get(code), dtype=numpy.float64)
    want = frames[k].astype(numpy.float64)
    if want.shape[1] == 2:
        want = numpy.hstack([want, numpy.zeros((len(want), 1))])
    assert points.shape == want.shape, (points.shape, want.shape)
    worst = float(numpy.abs(points - want).max())
    assert worst <= 1e-7 * scale, "time code %g: points differ by %g" % (code, worst)
    extent = numpy.array(mesh.GetExtentAttr().Get(code), dtype=numpy.float64)
    computed = numpy.array(UsdGeom.Boundable.ComputeExtentFromPlugins(mesh, Usd.TimeCode(code)), dtype=numpy.float64)
    assert numpy.array_equal(extent, computed), "time code %g: extent %s, computed %s" % (code, extent, computed)
print("usd-core: %d time codes, %d points, no validator reports" % (len(codes), len(frames[0])))
