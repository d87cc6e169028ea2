"""A GLB file of morphcl as pygltflib (an independent glTF reader) reads it: one morph target per frame with POSITION
min/max equal to the data's bounds, a LINEAR weights animation whose key k sits at k / fps (frame number k on scene
frame k), one-hot weights, and base + target k equal to frame k of the NPY file (float rounding).

usage: python3 check_glb.py FRAMES.glb FRAMES.npy FPS
"""
import sys

import numpy
import pygltflib

glb, npy, fps = sys.argv[1], sys.argv[2], float(sys.argv[3])
frames = numpy.load(npy).astype(numpy.float64)
n = len(frames)
gltf = pygltflib.GLTF2().load(glb)
blob = gltf.binary_blob()
SIZES = {"SCALAR": 1, "VEC3": 3}


def values(index):
    accessor = gltf.accessors[index]
    assert accessor.componentType == pygltflib.FLOAT, accessor.componentType
    view = gltf.bufferViews[accessor.bufferView]
    width = SIZES[accessor.type]
    start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
    data = numpy.frombuffer(blob, dtype="<f4", count=accessor.count * width, offset=start)
    return accessor, data.reshape(accessor.count, width).astype(numpy.float64)


primitive = gltf.meshes[0].primitives[0]
assert len(primitive.targets) == n, "%d targets for %d frames" % (len(primitive.targets), n)
_, base = values(primitive.attributes.POSITION)
scale = float(numpy.abs(frames).max())
for k, target in enumerate(primitive.targets):
    accessor, delta = values(target["POSITION"] if isinstance(target, dict) else target.POSITION)
    assert accessor.min == delta.min(axis=0).astype(numpy.float32).tolist(), "target %d: min" % k
    assert accessor.max == delta.max(axis=0).astype(numpy.float32).tolist(), "target %d: max" % k
    worst = float(numpy.abs(base + delta - frames[k]).max())
    assert worst <= 2.5e-7 * scale, "frame %d differs by %g" % (k + 1, worst)
animation = gltf.animations[0]
sampler = animation.samplers[animation.channels[0].sampler]
assert animation.channels[0].target.path == "weights"
assert sampler.interpolation == "LINEAR"
_, times = values(sampler.input)
want = numpy.arange(1, n + 1, dtype=numpy.float64) / fps
assert numpy.abs(times[:, 0] - want).max() <= 1e-6 * want.max(), "key times %s" % times[:, 0]
_, weights = values(sampler.output)
assert numpy.array_equal(weights.reshape(n, n), numpy.eye(n)), "weights are not one-hot"
print("pygltflib: %d targets, keys at 1/fps .. %d/fps" % (n, n))
