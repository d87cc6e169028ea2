"""Frames of morphcl as Debian's Blender shows them, headless: the first frame's OBJ imported with the axes kept, a
Mesh Cache modifier reading the PC2 and the MDD with Frame Start = 1, and the GLB through Blender's glTF importer;
at several scene frames the evaluated vertices must equal the NPY frame of the same number (float rounding). The
first frame's PLY, imported, must equal frame 1 (Blender 3.4's PLY importer keeps the file's axes; it has no axis
options).

usage: blender -b --factory-startup --python blender_check.py -- FRAME1.obj FRAME1.ply FRAMES.pc2 FRAMES.mdd
       FRAMES.glb FRAMES.npy
"""
import sys

import bpy
import numpy

obj_path, ply_path, pc2, mdd, glb, npy = sys.argv[sys.argv.index("--") + 1:]
frames = numpy.load(npy).astype(numpy.float64)
n = len(frames)
scale = float(numpy.abs(frames).max())
scene_frames = sorted({1, 2, (n + 1) // 2, n})
failures = []


def evaluated(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).to_mesh()
    co = numpy.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    obj.evaluated_get(depsgraph).to_mesh_clear()
    return co.reshape(-1, 3)


def compare(what, obj, to_file_axes=lambda v: v, tolerance=1e-6, at=None):
    for k in at or scene_frames:
        bpy.context.scene.frame_set(k)
        got = to_file_axes(evaluated(obj))
        if got.shape != frames[k - 1].shape:
            failures.append("%s: scene frame %d has %s vertices, frame %d has %s" % (what, k, got.shape, k,
                                                                                    frames[k - 1].shape))
            continue
        worst = float(numpy.abs(got - frames[k - 1]).max())
        if worst > tolerance * scale:
            failures.append("%s: scene frame %d differs from frame %d by %g" % (what, k, k, worst))
    print("blender %s: scene frames %s checked" % (what, at or scene_frames))


bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.frame_start = 1
bpy.context.scene.frame_end = n
# The importer's default axis conversion turns the mesh by 90 degrees about X; Y forward, Z up keeps the file's axes.
bpy.ops.wm.obj_import(filepath=obj_path, forward_axis="Y", up_axis="Z")
base = bpy.context.selected_objects[0]
for cache_format, path in (("PC2", pc2), ("MDD", mdd)):
    modifier = base.modifiers.new("morphcl", "MESH_CACHE")
    modifier.cache_format = cache_format
    modifier.filepath = path
    modifier.frame_start = 1  # the default, 0, shows frame k + 1 at scene frame k
    compare("Mesh Cache " + cache_format, base)
    base.modifiers.remove(modifier)

bpy.ops.object.select_all(action="DESELECT")
bpy.ops.import_mesh.ply(filepath=ply_path)
compare("PLY importer", bpy.context.selected_objects[0], at=[1])

# The glTF importer converts glTF's Y up to Blender's Z up: Blender (x, y, z) is glTF (x, z, -y). Debian's Blender
# 3.4 importer fails with its default shading on numpy 1.24 and later (np.bool); SMOOTH avoids that code path.
bpy.ops.object.select_all(action="DESELECT")
bpy.ops.import_scene.gltf(filepath=glb, import_shading="SMOOTH")
imported = [o for o in bpy.context.selected_objects if o.type == "MESH"]
if len(imported) != 1:
    failures.append("glTF: %d mesh objects imported" % len(imported))
else:
    compare("glTF importer", imported[0], lambda v: numpy.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1), 2.5e-7 * 4)

for failure in failures:
    print("FAILED:", failure)
sys.exit(1 if failures else 0)
