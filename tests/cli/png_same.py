"""Compares two PNG pictures (python3 stdlib only: 8-bit RGB or RGBA, not interlaced) below a band
of rows at the top (titles).

usage: png_same.py A.png B.png SKIP_ROWS
  Exit 0 when the pixels of every row from SKIP_ROWS on are the same, 1 (with the number of rows
  that differ) when not.
"""
import struct, sys, zlib


def rows(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit("png_same: %s: not a PNG" % path)
    pos, idat, head = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            head = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, colour, _, _, interlace = head
    if depth != 8 or colour not in (2, 6) or interlace:
        sys.exit("png_same: %s: only 8-bit RGB or RGBA, not interlaced" % path)
    bpp = 3 if colour == 2 else 4
    raw, stride, out, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out.append(bytes(line))
        prev = line
    return out


a, b, skip = rows(sys.argv[1]), rows(sys.argv[2]), int(sys.argv[3])
if len(a) != len(b):
    sys.exit("png_same: the pictures differ in size")
diff = sum(1 for y in range(skip, len(a)) if a[y] != b[y])
print("png_same: %d of %d rows below row %d differ" % (diff, len(a) - skip, skip))
sys.exit(1 if diff else 0)
