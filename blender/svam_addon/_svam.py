# svam Blender add-on: ctypes binding to libsvam (no Blender imports here, so the
# binding can be tested and reused outside Blender).
import ctypes
import json
import os

# Values of include/svam/common.h's svam_status and io.h's svam_mesh_format that the
# add-on uses (tests/blender/test_constants.py checks them against the headers).
SVAM_OK = 0
SVAM_E_INVALID_ARG = 2
SVAM_E_CANCELLED = 9
SVAM_FORMAT_STL_BINARY = 1

_PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_double)
_LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p)


class Allocator(ctypes.Structure):
    _fields_ = [("malloc_fn", ctypes.c_void_p), ("realloc_fn", ctypes.c_void_p),
                ("free_fn", ctypes.c_void_p), ("user", ctypes.c_void_p)]


class Ctx(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_size_t), ("allocator", Allocator),
                ("progress", _PROGRESS_FN), ("progress_user", ctypes.c_void_p),
                ("log", _LOG_FN), ("log_user", ctypes.c_void_p),
                ("message", ctypes.c_char * 512)]


class Mesh(ctypes.Structure):
    _fields_ = [("V", ctypes.POINTER(ctypes.c_double)), ("T", ctypes.POINTER(ctypes.c_uint32)),
                ("nv", ctypes.c_size_t), ("nt", ctypes.c_size_t)]


class Input(ctypes.Structure):
    _fields_ = [("mesh", ctypes.POINTER(Mesh)), ("name", ctypes.c_char_p)]


class SvamError(Exception):
    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


def find_library(extra_path=""):
    """The first libsvam found: the preference path, next to the add-on, then the system."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = []
    if extra_path:
        candidates.append(extra_path)
    candidates += [os.path.join(here, "libsvam.so"), os.path.join(here, "lib", "libsvam.so")]
    env = os.environ.get("SVAM_LIBRARY")
    if env:
        candidates.insert(0, env)
    for c in candidates:
        if c and os.path.isfile(c):
            return c
    return "libsvam.so.0"


class Library:
    def __init__(self, path=""):
        self.path = find_library(path)
        lib = ctypes.CDLL(self.path)
        self.lib = lib
        lib.svam_version.restype = ctypes.c_char_p
        lib.svam_sizeof_ctx.restype = ctypes.c_size_t
        lib.svam_sizeof_options.restype = ctypes.c_size_t
        lib.svam_sizeof_result.restype = ctypes.c_size_t
        lib.svam_ctx_init.argtypes = [ctypes.POINTER(Ctx)]
        lib.svam_options_init.argtypes = [ctypes.c_void_p]
        lib.svam_options_set.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_double]
        lib.svam_generate.argtypes = [ctypes.POINTER(Ctx), ctypes.POINTER(Input), ctypes.c_size_t,
                                      ctypes.POINTER(Mesh), ctypes.c_void_p, ctypes.c_void_p]
        lib.svam_result_material.argtypes = [ctypes.c_void_p, ctypes.c_int]
        lib.svam_result_material.restype = ctypes.POINTER(Mesh)
        lib.svam_result_report.argtypes = [ctypes.c_void_p]
        lib.svam_result_report.restype = ctypes.c_void_p
        lib.svam_result_free.argtypes = [ctypes.POINTER(Ctx), ctypes.c_void_p]
        lib.svam_report_json.argtypes = [ctypes.POINTER(Ctx), ctypes.c_void_p, ctypes.c_void_p,
                                         ctypes.POINTER(Input), ctypes.c_size_t,
                                         ctypes.POINTER(ctypes.c_void_p)]
        lib.svam_free.argtypes = [ctypes.POINTER(Ctx), ctypes.c_void_p]
        lib.svam_io_read_mesh.argtypes = [ctypes.POINTER(Ctx), ctypes.c_char_p, ctypes.c_void_p,
                                          ctypes.POINTER(Mesh)]
        lib.svam_mesh_free.argtypes = [ctypes.POINTER(Ctx), ctypes.POINTER(Mesh)]
        lib.svam_io_write_mesh.argtypes = [ctypes.POINTER(Ctx), ctypes.c_char_p, ctypes.POINTER(Mesh),
                                           ctypes.c_int]
        if lib.svam_sizeof_ctx() != ctypes.sizeof(Ctx):
            raise SvamError(-1, "libsvam at %s does not match this add-on (svam_ctx size)" % self.path)
        self.version = lib.svam_version().decode()

    def read_mesh(self, path):
        """(vertices, triangles) of a mesh file, as flat Python lists."""
        ctx = Ctx()
        self.lib.svam_ctx_init(ctypes.byref(ctx))
        m = Mesh()
        st = self.lib.svam_io_read_mesh(ctypes.byref(ctx), path.encode(), None, ctypes.byref(m))
        if st:
            raise SvamError(st, ctx.message.decode(errors="replace"))
        try:
            return list(m.V[:3 * m.nv]), list(m.T[:3 * m.nt])
        finally:
            self.lib.svam_mesh_free(ctypes.byref(ctx), ctypes.byref(m))

    def write_mesh(self, path, verts, tris):
        ctx = Ctx()
        self.lib.svam_ctx_init(ctypes.byref(ctx))
        m, keep = _mesh(verts, tris)
        st = self.lib.svam_io_write_mesh(ctypes.byref(ctx), path.encode(), ctypes.byref(m),
                                         SVAM_FORMAT_STL_BINARY)
        if st:
            raise SvamError(st, ctx.message.decode(errors="replace"))

    def generate(self, components, outline, options, progress=None, cancelled=None):
        """components: list of (name, verts, tris) with flat coordinate / index lists;
        outline: (verts, tris) or None; options: dict of svam_options fields.
        progress(stage, fraction) is called from the calling thread; cancelled() -> bool.
        Returns (material_1, material_2, report dict), each material (verts, tris)."""
        ctx = Ctx()
        self.lib.svam_ctx_init(ctypes.byref(ctx))

        def on_progress(user, stage, fraction):
            if progress:
                progress(stage.decode(), fraction)
            return 1 if (cancelled and cancelled()) else 0

        cb = _PROGRESS_FN(on_progress)
        ctx.progress = cb
        opt = ctypes.create_string_buffer(self.lib.svam_sizeof_options())
        self.lib.svam_options_init(opt)
        for k, v in options.items():
            if self.lib.svam_options_set(opt, k.encode(), float(v)) != SVAM_OK:
                raise SvamError(SVAM_E_INVALID_ARG,
                                "svam option %r: unknown, or %r is not a value it can hold" % (k, v))
        keep = []
        inputs = (Input * len(components))()
        names = []
        for i, (name, verts, tris) in enumerate(components):
            m, arrays = _mesh(verts, tris)
            keep += [m, arrays]
            names.append(name.encode())
            inputs[i].mesh = ctypes.pointer(m)
            inputs[i].name = names[-1]
        outline_mesh = None
        if outline is not None:
            outline_mesh, arrays = _mesh(*outline)
            keep.append(arrays)
        res = ctypes.create_string_buffer(self.lib.svam_sizeof_result())
        st = self.lib.svam_generate(ctypes.byref(ctx), inputs, len(components),
                                    ctypes.byref(outline_mesh) if outline_mesh else None, opt, res)
        if st:
            raise SvamError(st, ctx.message.decode(errors="replace"))
        try:
            mats = []
            for k in range(2):
                m = self.lib.svam_result_material(res, k).contents
                mats.append((list(m.V[:3 * m.nv]), list(m.T[:3 * m.nt])))
            js = ctypes.c_void_p()
            rep = self.lib.svam_result_report(res)
            st = self.lib.svam_report_json(ctypes.byref(ctx), ctypes.c_void_p(rep), opt,
                                           inputs, len(components), ctypes.byref(js))
            if st:
                raise SvamError(st, ctx.message.decode(errors="replace"))
            report = json.loads(ctypes.string_at(js).decode())
            self.lib.svam_free(ctypes.byref(ctx), js)
            return mats[0], mats[1], report
        finally:
            self.lib.svam_result_free(ctypes.byref(ctx), res)


def _mesh(verts, tris):
    V = (ctypes.c_double * len(verts))(*verts)
    T = (ctypes.c_uint32 * len(tris))(*tris)
    m = Mesh(ctypes.cast(V, ctypes.POINTER(ctypes.c_double)),
             ctypes.cast(T, ctypes.POINTER(ctypes.c_uint32)), len(verts) // 3, len(tris) // 3)
    return m, (V, T)
