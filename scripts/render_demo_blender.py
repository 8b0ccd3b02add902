# Render a generated SVAM with Blender (Workbench), material 2 cut away above z = 0 so the
# layers around each component show:
#   blender -b --factory-startup --python scripts/render_demo_blender.py -- OUTDIR OUT.png
import glob
import os
import sys

import bpy

outdir, png = sys.argv[sys.argv.index("--") + 1:][:2]
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o, do_unlink=True)


def load(path, colour):
    bpy.ops.import_mesh.stl(filepath=path)
    o = bpy.context.selected_objects[0]
    m = bpy.data.materials.new(os.path.basename(path))
    m.diffuse_color = colour
    o.data.materials.append(m)
    return o


def cut_above(obj, z):
    """Keep the part of obj below the plane z (a Boolean with a big box)."""
    bpy.ops.mesh.primitive_cube_add(size=1, location=(0, 0, z + 500))
    cutter = bpy.context.active_object
    cutter.scale = (1000, 1000, 1000)
    mod = obj.modifiers.new("cut", "BOOLEAN")
    mod.operation = "DIFFERENCE"
    mod.object = cutter
    cutter.hide_render = True
    cutter.hide_viewport = True


m1 = load(os.path.join(outdir, "material_1.stl"), (0.12, 0.36, 0.85, 1))
m2 = load(os.path.join(outdir, "material_2.stl"), (0.95, 0.55, 0.16, 1))
for c in sorted(glob.glob(os.path.join(outdir, "inputs", "component_*.stl"))):
    load(c, (0.6, 0.6, 0.6, 1))
cut_above(m1, 0.0)
cut_above(m2, 0.0)
scene = bpy.context.scene
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.color_type = "MATERIAL"
scene.render.resolution_x, scene.render.resolution_y = 900, 600
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
cam.location = (0, -42, 40)
cam.rotation_euler = (0.82, 0, 0)
scene.camera = cam
scene.render.filepath = png
bpy.ops.render.render(write_still=True)
