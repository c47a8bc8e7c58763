"""The ctypes structures mirror the C headers: every size, field offset and field size is compared
with a C program compiled against include/cshell/ (a mismatch would corrupt memory silently)."""
import ctypes
import os
import subprocess

from cshell import _lib
from conftest import ROOT

HEADERS = ["base.h", "rod.h", "newton.h", "target.h", "design_opt.h", "design_optimize.h", "optimizer.h",
           "linkage.h", "linkage_format.h", "deploy.h", "linkage_picture.h", "design.h", "design_format.h",
           "design_family.h", "design_family_def.h", "design_edit.h", "fab.h", "scenario.h", "plot.h", "surface.h",
           "surface_shape.h", "drawing.h", "states.h", "linkage_loads.h",
           "analysis.h", "linkage_modes.h", "kit.h",
           "planarize.h", "flatten.h", "linkage_cables.h"]


def c_layout(tmp_path):
    lines = ["#include <stddef.h>", "#include <stdio.h>"]
    lines += ['#include "cshell/%s"' % h for h in HEADERS]
    lines.append("int main(void) {")
    for name, cls in _lib.MIRRORED.items():
        lines.append('printf("%s %%zu\\n", sizeof(%s));' % (name, name))
        for field, _ in cls._fields_:
            cf = _lib.C_FIELD_NAMES.get(field, field)
            lines.append('printf("%s.%s %%zu\\n", offsetof(%s, %s));' % (name, field, name, cf))
            lines.append('printf("%s.%s:size %%zu\\n", sizeof(((%s *)0)->%s));' % (name, field, name, cf))
    for name in _lib.OPAQUE:
        lines.append('printf("%s %%zu\\n", sizeof(%s));' % (name, name))
    lines.append("return 0; }")
    src, exe = tmp_path / "layout.c", tmp_path / "layout"
    src.write_text("\n".join(lines) + "\n")
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-std=c17", "-I", os.path.join(ROOT, "include"), "-I/usr/include/suitesparse",
                    str(src), "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return dict((k, int(v)) for k, v in (line.split() for line in out.splitlines()))


def test_struct_layouts_match_headers(tmp_path):
    c = c_layout(tmp_path)
    mismatches = []
    for name, cls in _lib.MIRRORED.items():
        if ctypes.sizeof(cls) != c[name]:
            mismatches.append("sizeof(%s): C %d, ctypes %d" % (name, c[name], ctypes.sizeof(cls)))
        for field, _ in cls._fields_:
            off = getattr(cls, field).offset
            if off != c[name + "." + field]:
                mismatches.append("%s.%s: C offset %d, ctypes %d" % (name, field, c[name + "." + field], off))
            size = getattr(cls, field).size
            if size != c[name + "." + field + ":size"]:
                mismatches.append("%s.%s: C size %d, ctypes %d" % (name, field, c[name + "." + field + ":size"], size))
    for name, cls in _lib.OPAQUE.items():
        if ctypes.sizeof(cls) < c[name]:
            mismatches.append("sizeof(%s): C %d, opaque stand-in only %d" % (name, c[name], ctypes.sizeof(cls)))
    assert not mismatches, "\n".join(mismatches)
    assert len(_lib.MIRRORED) >= 28
