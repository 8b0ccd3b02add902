# tests/blender/test_constants.py — the add-on's copies of svam's enum values
# (blender/svam_addon/_svam.py) equal the values the headers give them.
# Usage: python3 test_constants.py SOURCE_ROOT
import ast
import os
import re
import sys

root = sys.argv[1]


def enum_values(header, enum):
    """{name: value} of a C enum, implicit values counted on from the last explicit one."""
    text = open(os.path.join(root, "include", "svam", header)).read()
    body = re.search(r"typedef enum %s \{(.*?)\}" % enum, text, re.S).group(1)
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    values, nxt = {}, 0
    for item in body.split(","):
        item = item.strip()
        if not item:
            continue
        name, _, val = item.partition("=")
        nxt = int(val.strip(), 0) if val.strip() else nxt
        values[name.strip()] = nxt
        nxt += 1
    return values


header = enum_values("common.h", "svam_status")
header.update(enum_values("io.h", "svam_mesh_format"))
# the add-on's module-level constants, read without importing it (no ctypes load)
tree = ast.parse(open(os.path.join(root, "blender", "svam_addon", "_svam.py")).read())
addon = {t.id: node.value.value for node in tree.body if isinstance(node, ast.Assign)
         for t in node.targets if isinstance(t, ast.Name) and t.id.startswith("SVAM_")
         and isinstance(node.value, ast.Constant)}
failed = 0
if len(addon) < 4:
    print("FAIL: only %d SVAM_ constants found in _svam.py" % len(addon))
    failed += 1
for name, value in sorted(addon.items()):
    if header.get(name) != value:
        print("FAIL: _svam.py %s = %r, the header says %r" % (name, value, header.get(name)))
        failed += 1
# no bare status or format number left where a name belongs
src = open(os.path.join(root, "blender", "svam_addon", "_svam.py")).read()
for pattern in (r"SvamError\(\s*\d", r"byref\(m\),\s*\d"):
    if re.search(pattern, src):
        print("FAIL: a bare number where a named constant belongs: %s" % pattern)
        failed += 1
print("%d constants checked, %d failed" % (len(addon), failed))
sys.exit(1 if failed else 0)
