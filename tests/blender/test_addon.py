# Run by the test suite as:
#   blender -b --factory-startup --python tests/blender/test_addon.py -- ADDON_PARENT_DIR OUT_PNG
# with SVAM_LIBRARY naming the built libsvam.so. Exits 0 when every check passed.
import os
import sys

import addon_utils
import bmesh
import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
addon_parent, out_png = argv[0], argv[1]
sys.path.insert(0, addon_parent)
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def clear_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)


def add_box(name, size, loc):
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=loc)
    o = bpy.context.active_object
    o.name = name
    o.scale = size
    bpy.ops.object.transform_apply(location=False, rotation=False, scale=True)
    return o


def mesh_stats(obj):
    """(closed and 2-manifold, signed volume) of an object's mesh in world space."""
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.transform(obj.matrix_world)
    closed = all(len(e.link_faces) == 2 for e in bm.edges) and len(bm.faces) > 0
    vol = bm.calc_volume(signed=True)
    bm.free()
    return closed, vol


addon_utils.enable("svam_addon", default_set=True)
check("svam_addon" in bpy.context.preferences.addons, "add-on enabled")
check(hasattr(bpy.types, "SVAM_PT_panel"), "panel registered in the SVAM tab")

clear_scene()
outline = add_box("Outline", (24, 16, 8), (0, 0, 0))
comps = [add_box("R1", (3, 2, 1.5), (-6, -2, 0)), add_box("C1", (2, 2, 2), (5, 3, 0)),
         add_box("U1", (4, 3, 1), (4, -3, 0.5))]
comps[2].rotation_euler = (0.3, 0.2, 0.7)
bpy.ops.object.select_all(action="DESELECT")
for c in comps:
    c.select_set(True)
bpy.context.view_layer.objects.active = comps[0]
s = bpy.context.scene.svam
s.layers = 4
s.tolerance = 0  # one mesh: this test is about the add-on, not convergence
s.outline_source = "OBJECT"
s.outline_object = outline

res = bpy.ops.svam.create()
check(res == {"FINISHED"}, "Create SVAM finished (%s)" % res)
m1 = bpy.data.objects.get("SVAM material 1")
m2 = bpy.data.objects.get("SVAM material 2")
check(m1 is not None and m2 is not None, "both material objects exist")
if m1 and m2:
    check(m1.users_collection[0].name == "SVAM" and m2.users_collection[0].name == "SVAM",
          "the objects live in the SVAM collection")
    mat1, mat2 = m1.data.materials[0], m2.data.materials[0]
    check(mat1.name != mat2.name, "two distinct materials")
    check(mat1.diffuse_color[2] > mat1.diffuse_color[0], "material 1 is blue")
    check(mat2.diffuse_color[0] > mat2.diffuse_color[2], "material 2 is orange")
    c1, v1 = mesh_stats(m1)
    c2, v2 = mesh_stats(m2)
    check(c1 and c2, "both meshes are closed 2-manifolds")
    vc = sum(mesh_stats(c)[1] for c in comps)
    vo = mesh_stats(outline)[1]
    rel = abs(v1 + v2 + vc - vo) / vo
    check(rel < 1e-6, "V1 + V2 + V(components) = V(outline) (relative error %.2e)" % rel)
    check(bool(s.summary), "the panel shows the report's figures: %s" % s.summary)
    # re-running replaces the objects instead of adding more
    bpy.ops.object.select_all(action="DESELECT")
    for c in comps:
        c.select_set(True)
    res = bpy.ops.svam.create()
    n = len([o for o in bpy.data.objects if o.name.startswith("SVAM material")])
    check(res == {"FINISHED"} and n == 2, "re-running replaces the two objects (%d)" % n)

    # a picture of the result (Workbench)
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = 640, 400
    scene.render.filepath = out_png
    outline.hide_render = True
    cam_data = bpy.data.cameras.new("cam")
    cam = bpy.data.objects.new("cam", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (18, -26, 22)
    cam.rotation_euler = (0.95, 0, 0.6)
    scene.camera = cam
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(out_png) and os.path.getsize(out_png) > 1000, "rendered %s" % out_png)

# a bad input: an open component gives an error report, not a crash
bm = bmesh.new()
bm.from_mesh(comps[1].data)
bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
bm.to_mesh(comps[1].data)
bm.free()
bpy.ops.object.select_all(action="DESELECT")
for c in comps:
    c.select_set(True)
try:
    res = bpy.ops.svam.create()
    check(res == {"CANCELLED"}, "an open component is refused (%s)" % res)
except RuntimeError as e:  # operator ERROR reports surface as RuntimeError in scripts
    check("boundary edges" in str(e) and "C1" in str(e), "an open component is refused: %s" % e)

print("%d failures" % len(failures))
sys.stdout.flush()
os._exit(1 if failures else 0)
