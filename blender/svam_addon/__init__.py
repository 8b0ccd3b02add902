# svam — design spatially-variant anisotropic metamaterials where the circuit is designed.
# A Blender add-on over libsvam (ctypes): select the components, pick the outline, press
# "Create SVAM"; two mesh objects, one per material, appear in place.
bl_info = {
    "name": "SVAM",
    "author": "svam developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > SVAM",
    "description": "Layered anisotropic metamaterial between the components of a volumetric circuit",
    "category": "Mesh",
}

import threading

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from . import _svam

COLLECTION = "SVAM"
OBJECT_NAMES = ("SVAM material 1", "SVAM material 2")
MATERIAL_COLOURS = ((0.10, 0.35, 0.90, 1.0), (0.95, 0.50, 0.10, 1.0))  # blue, orange

_library = None


def library(context):
    global _library
    prefs = context.preferences.addons[__package__].preferences if __package__ in context.preferences.addons else None
    path = prefs.library_path if prefs else ""
    if _library is None or (path and _library.path != path):
        _library = _svam.Library(bpy.path.abspath(path) if path else "")
    return _library


class SVAM_Preferences(bpy.types.AddonPreferences):
    bl_idname = __package__
    library_path: StringProperty(name="libsvam", subtype="FILE_PATH",
                                 description="Path of libsvam.so (empty: next to the add-on, then the system)")

    def draw(self, context):
        self.layout.prop(self, "library_path")


def _is_mesh(self, obj):
    return obj.type == "MESH"


class SVAM_Settings(bpy.types.PropertyGroup):
    layers: IntProperty(name="Layers", default=8, min=1, max=1000)
    outline_source: EnumProperty(name="Outline", items=[
        ("OBJECT", "Object", "A mesh object of the scene is the outline"),
        ("FILE", "File", "A shapefile (STL/OBJ) is the outline")], default="OBJECT")
    outline_object: PointerProperty(name="Outline object", type=bpy.types.Object, poll=_is_mesh)
    outline_file: StringProperty(name="Shapefile", subtype="FILE_PATH")
    fill: FloatProperty(name="Fill factor", default=0.5, min=0.01, max=0.99)
    eps1: FloatProperty(name="ε1", default=10.0, min=1.0, description="Permittivity of material 1 (touches the components)")
    eps2: FloatProperty(name="ε2", default=2.5, min=1.0, description="Permittivity of material 2")
    mesh_size: FloatProperty(name="Mesh size", default=0.0, min=0.0, description="Tet edge length near components (0 = automatic)")
    tolerance: FloatProperty(name="Tolerance", default=0.1, min=0.0, description="How far an interface may lie from the converged field's, mm (the mesh is refined until it holds; 0 = one mesh, faster)")
    export_dir: StringProperty(name="Export to", subtype="DIR_PATH", default="//svam_print/")
    # the last run's figures, shown in the panel
    summary: StringProperty(default="")


def _world_mesh(obj, depsgraph):
    """Flat (verts, tris) of an object's evaluated mesh in world coordinates."""
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        me.calc_loop_triangles()
        mw = obj.matrix_world
        verts = []
        for v in me.vertices:
            w = mw @ v.co
            verts += [w.x, w.y, w.z]
        tris = []
        for t in me.loop_triangles:
            tris += list(t.vertices)
        return verts, tris
    finally:
        ev.to_mesh_clear()


def _material(name, colour):
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.diffuse_color = colour
    return mat


def _replace_results(context, mats):
    coll = bpy.data.collections.get(COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(COLLECTION)
        context.scene.collection.children.link(coll)
    for name in OBJECT_NAMES:
        old = bpy.data.objects.get(name)
        if old is not None:
            me = old.data
            bpy.data.objects.remove(old, do_unlink=True)
            if me.users == 0:
                bpy.data.meshes.remove(me)
    for k, (verts, tris) in enumerate(mats):
        me = bpy.data.meshes.new(OBJECT_NAMES[k])
        me.from_pydata([verts[i:i + 3] for i in range(0, len(verts), 3)], [],
                       [tris[i:i + 3] for i in range(0, len(tris), 3)])
        me.update()
        me.materials.append(_material("SVAM material %d" % (k + 1), MATERIAL_COLOURS[k]))
        obj = bpy.data.objects.new(OBJECT_NAMES[k], me)
        coll.objects.link(obj)


def _summary(report):
    p = report.get("physics", {})
    m = report.get("materials", [{}, {}])
    return ("ε_o %.3g  ε_e %.3g  a %.3g|thickest layer %.3g mm, f_c %.3g GHz|"
            "V1 %.4g  V2 %.4g mm³|%.2f s" % (
                p.get("eps_o", 0), p.get("eps_e", 0), p.get("stretch", 0),
                p.get("thickest_layer_mm", 0), p.get("f_c_ghz", 0),
                m[0].get("volume", 0), m[1].get("volume", 0),
                report.get("stages", {}).get("total_seconds", 0)))


def _gather(context, op):
    """Components and outline from the scene, or None after reporting why."""
    s = context.scene.svam
    depsgraph = context.evaluated_depsgraph_get()
    outline_obj = s.outline_object if s.outline_source == "OBJECT" else None
    comps = [o for o in context.selected_objects if o.type == "MESH" and o is not outline_obj
             and o.name not in OBJECT_NAMES]
    if not comps:
        op.report({"ERROR"}, "SVAM: select the component mesh objects first")
        return None
    components = [(o.name,) + _world_mesh(o, depsgraph) for o in comps]
    if s.outline_source == "OBJECT":
        if outline_obj is None:
            op.report({"ERROR"}, "SVAM: choose the outline object (or a shapefile)")
            return None
        outline = _world_mesh(outline_obj, depsgraph)
    else:
        if not s.outline_file:
            op.report({"ERROR"}, "SVAM: choose a shapefile (or an outline object)")
            return None
        outline = library(context).read_mesh(bpy.path.abspath(s.outline_file))
    options = {"layers": s.layers, "fill": s.fill, "eps1": s.eps1, "eps2": s.eps2,
               "mesh_size": s.mesh_size, "tolerance": s.tolerance}
    return components, outline, options


class SVAM_OT_create(bpy.types.Operator):
    """Fill the space between the selected components with the layered metamaterial"""
    bl_idname = "svam.create"
    bl_label = "Create SVAM"
    bl_options = {"REGISTER"}

    _thread = None
    _timer = None

    def _run(self, job):
        try:
            job["result"] = library(self._context).generate(
                *job["args"], progress=lambda st, f: job.update(stage=st, fraction=f),
                cancelled=lambda: job["cancel"])
        except Exception as e:  # reported from the main thread
            job["error"] = e

    def _finish(self, context, job):
        if "error" in job:
            e = job["error"]
            if getattr(e, "status", None) == _svam.SVAM_E_CANCELLED:
                self.report({"WARNING"}, "SVAM: cancelled")
            else:
                self.report({"ERROR"}, "SVAM: %s" % e)
            return {"CANCELLED"}
        m1, m2, report = job["result"]
        _replace_results(context, (m1, m2))
        context.scene.svam.summary = _summary(report)
        self.report({"INFO"}, "SVAM: %s" % context.scene.svam.summary.replace("|", "; "))
        return {"FINISHED"}

    def execute(self, context):
        # Synchronous (headless Blender, scripts): progress still goes to the window
        # manager's indicator when there is one.
        try:
            args = _gather(context, self)
        except _svam.SvamError as e:
            self.report({"ERROR"}, "SVAM: %s" % e)
            return {"CANCELLED"}
        if args is None:
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 100)
        job = {"args": args, "cancel": False}
        self._context = context
        try:
            self._run(job)
        finally:
            wm.progress_end()
        return self._finish(context, job)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            args = _gather(context, self)
        except (_svam.SvamError, OSError) as e:
            self.report({"ERROR"}, "SVAM: %s" % e)
            return {"CANCELLED"}
        if args is None:
            return {"CANCELLED"}
        self._context = context
        self._job = {"args": args, "cancel": False, "stage": "start", "fraction": 0.0}
        self._thread = threading.Thread(target=self._run, args=(self._job,), daemon=True)
        self._thread.start()
        wm = context.window_manager
        wm.progress_begin(0, 100)
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        wm = context.window_manager
        if event.type == "ESC":
            self._job["cancel"] = True  # svam returns "cancelled" at its next progress call
        if event.type == "TIMER":
            wm.progress_update(int(100 * self._job.get("fraction", 0)))
            context.workspace.status_text_set("SVAM: %s %d%% (Esc cancels)" % (
                self._job.get("stage", ""), int(100 * self._job.get("fraction", 0))))
            if not self._thread.is_alive():
                wm.event_timer_remove(self._timer)
                wm.progress_end()
                context.workspace.status_text_set(None)
                return self._finish(context, self._job)
        return {"RUNNING_MODAL"}


class SVAM_OT_export(bpy.types.Operator):
    """Write the two material meshes as STL files for a slicer"""
    bl_idname = "svam.export"
    bl_label = "Export for printing"

    def execute(self, context):
        import os
        out = bpy.path.abspath(context.scene.svam.export_dir)
        objs = [bpy.data.objects.get(n) for n in OBJECT_NAMES]
        if any(o is None for o in objs):
            self.report({"ERROR"}, "SVAM: press Create SVAM first")
            return {"CANCELLED"}
        os.makedirs(out, exist_ok=True)
        for k, o in enumerate(objs):
            verts, tris = _world_mesh(o, context.evaluated_depsgraph_get())
            try:
                library(context).write_mesh(os.path.join(out, "material_%d.stl" % (k + 1)), verts, tris)
            except _svam.SvamError as e:
                self.report({"ERROR"}, "SVAM: %s" % e)
                return {"CANCELLED"}
        self.report({"INFO"}, "SVAM: wrote %s" % out)
        return {"FINISHED"}


class SVAM_PT_panel(bpy.types.Panel):
    bl_label = "SVAM"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "SVAM"

    def draw(self, context):
        s = context.scene.svam
        col = self.layout.column()
        col.prop(s, "layers")
        col.prop(s, "outline_source", expand=True)
        col.prop(s, "outline_object" if s.outline_source == "OBJECT" else "outline_file")
        col.prop(s, "fill")
        row = col.row()
        row.prop(s, "eps1")
        row.prop(s, "eps2")
        col.prop(s, "mesh_size")
        col.prop(s, "tolerance")
        col.operator("svam.create", icon="MOD_ARRAY")
        if s.summary:
            box = col.box()
            for line in s.summary.split("|"):
                box.label(text=line)
        col.prop(s, "export_dir")
        col.operator("svam.export", icon="EXPORT")


classes = (SVAM_Preferences, SVAM_Settings, SVAM_OT_create, SVAM_OT_export, SVAM_PT_panel)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.svam = PointerProperty(type=SVAM_Settings)


def unregister():
    del bpy.types.Scene.svam
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
