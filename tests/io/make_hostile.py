#!/usr/bin/env python3
"""Regenerates tests/io/hostile/: small malformed mesh files, one defect each.
The expected status and message of each are in test_io.c (hostile_cases)."""
import os, struct, zlib

D = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hostile")
os.makedirs(D, exist_ok=True)

def put(name, data):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(D, name), "wb") as f:
        f.write(data)

def tri(v, n=(0, 0, 1)):
    return struct.pack("<12fH", *n, *[c for p in v for c in p], 0)

T0 = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
T1 = [(0, 0, 0), (0, 1, 0), (0, 0, 1)]

def binstl(tris, count=None, header=b"hostile binary"):
    h = header.ljust(80, b"\0")
    return h + struct.pack("<I", len(tris) if count is None else count) + b"".join(tris)

def facet(v):
    s = "facet normal 0 0 1\n outer loop\n"
    for p in v:
        s += "  vertex %s %s %s\n" % p
    return s + " endloop\nendfacet\n"

put("empty.stl", b"")
put("empty.obj", b"")
put("whitespace_only.stl", "  \n\t\n")
put("short_header.stl", b"\0" * 40)
put("truncated_binary.stl", binstl([tri(T0), tri(T1)])[:84 + 50 + 10])
put("count_overflow.stl", binstl([tri(T0)], count=0xFFFFFFFF))
put("count_mismatch_trailing.stl", binstl([tri(T0), tri(T1)], count=1))
put("binary_zero_count.stl", binstl([]))
put("binary_nan.stl", binstl([tri(T0), tri([(0, 0, 0), (1, 1, 1), (float("nan"), 0, 0)])]))
put("binary_inf.stl", binstl([tri([(0, 0, 0), (float("inf"), 0, 0), (0, 1, 0)])]))
put("solid_header_truncated_binary.stl",
    binstl([tri(T0), tri(T1)], header=b"solid exported by a CAD tool")[:150])
put("ascii_nan.stl", "solid a\n" + facet(T0) + facet([(0, 0, 0), ("nan", 0, 0), (0, 1, 0)]) + "endsolid a\n")
put("ascii_overflow_number.stl", "solid a\n" + facet([(0, 0, 0), ("1e999", 0, 0), (0, 1, 0)]) + "endsolid a\n")
put("ascii_missing_endloop.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendfacet\nendsolid a\n")
put("ascii_two_vertices.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid a\n")
put("ascii_truncated.stl", "solid a\n" + facet(T0) + "facet normal 0 0 1\n outer loop\n  vertex 0 0")
put("ascii_missing_endsolid.stl", "solid a\n" + facet(T0))
put("ascii_bad_number.stl", "solid a\n" + facet([(0, 0, 0), (1, "abc", 0), (0, 1, 0)]) + "endsolid a\n")
put("ascii_hex_float.stl", "solid a\n" + facet([(0, 0, 0), ("0x1p3", 0, 0), (0, 1, 0)]) + "endsolid a\n")
put("ascii_no_facets.stl", "solid a\nendsolid a\n")
put("ascii_garbage_after.stl", "solid a\n" + facet(T0) + "endsolid a\nhello world\n")
put("ascii_facet_without_normal.stl", "solid a\nfacet 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n")
put("obj_index_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
put("obj_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 5\n")
put("obj_negative_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n")
put("obj_huge_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n")
put("obj_forward_reference.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n")
put("obj_nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
put("obj_inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n")
put("obj_two_coords.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n")
put("obj_face_two_vertices.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")
put("obj_bad_corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/x 2 3\n")
put("obj_texture_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n")
put("obj_normal_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//0 3//1\n")
put("obj_no_faces.obj", "# only points\nv 0 0 0\nv 1 0 0\nv 0 1 0\n")
put("obj_unknown_statement.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nbogus 1 2 3\nf 1 2 3\n")
put("obj_bad_number.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0,5\nf 1 2 3\n")
put("random_text.txt", "It was the best of times, it was the worst of times.\n")
png = (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
png += struct.pack(">I", zlib.crc32(png[12:29]))
idat = zlib.compress(b"\0\xff\0\0")
png += struct.pack(">I", len(idat)) + b"IDAT" + idat + struct.pack(">I", zlib.crc32(b"IDAT" + idat))
png += struct.pack(">I", 0) + b"IEND" + struct.pack(">I", zlib.crc32(b"IEND"))
put("not_a_mesh.png", png)
put("png_renamed.stl", png)
put("png_renamed.obj", png)
import zipfile
with zipfile.ZipFile(os.path.join(D, "zip_archive.3mf"), "w", zipfile.ZIP_STORED) as z:
    z.writestr(zipfile.ZipInfo("3D/3dmodel.model", date_time=(1980, 1, 1, 0, 0, 0)), "<model/>")
put("obj_renamed.stl", "# an OBJ file with the wrong extension, long enough to pass 84 bytes\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
