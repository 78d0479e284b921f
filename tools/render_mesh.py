#!/usr/bin/env python3
"""Render a scanforge mesh (binary PLY with normals) to a PNG, with the standard library only.

A z-buffer rasteriser: a perspective view, either orbiting the mesh or from a given eye
(`--eye`, for a room seen from inside); Gouraud-interpolated Lambert shading from a key and a
fill light set relative to the world's up (two-sided, so faces seen from behind are lit too),
level and upright faces in two colours, a little depth cueing and edge darkening, supersampling
for smooth edges, and an optional crop to the mesh. zlib and struct write the PNG.

  python3 tools/render_mesh.py scan.ply out.png [--up X,Y,Z] [--yaw DEG] [--pitch DEG] ...

The mesh is in the scan's world frame, the first camera's (x right, y down, z forward); `--up`
gives the world's up in that frame (default -y: the first camera held level). Yaw turns the
view left from the first camera's direction, pitch tilts it down.
tools/make-readme-picture.sh makes docs/images/scan.png with this.
"""

import argparse
import math
import os
import struct
import sys
import zlib

PLY_TYPES = {
    "char": "b", "int8": "b", "uchar": "B", "uint8": "B",
    "short": "h", "int16": "h", "ushort": "H", "uint16": "H",
    "int": "i", "int32": "i", "uint": "I", "uint32": "I",
    "float": "f", "float32": "f", "double": "d", "float64": "d",
}


def fail(message):
    print("render_mesh: " + message, file=sys.stderr)
    sys.exit(1)


def read_ply(path):
    """Vertices [(x, y, z)], normals [(nx, ny, nz)] or None, faces [(a, b, c)] of a binary PLY."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        fail(f"{path}: not a PLY file")
    header = data[:end].decode("ascii").splitlines()
    body = end + len("end_header\n")
    if "format binary_little_endian 1.0" not in header:
        fail(f"{path}: only binary little-endian PLY is read")
    elements = []  # (name, count, [(name, fmt)] or list property (count fmt, index fmt))
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"]:
            if words[1] == "list":
                elements[-1][2].append((words[4], ("list", PLY_TYPES[words[2]], PLY_TYPES[words[3]])))
            else:
                elements[-1][2].append((words[2], PLY_TYPES[words[1]]))
    vertices, normals, faces = [], None, []
    offset = body
    for name, count, props in elements:
        if name == "vertex":
            fmt = "<" + "".join(p[1] for p in props)
            size = struct.calcsize(fmt)
            names = [p[0] for p in props]
            ix, iy, iz = names.index("x"), names.index("y"), names.index("z")
            has_normals = all(n in names for n in ("nx", "ny", "nz"))
            if has_normals:
                inx, iny, inz = names.index("nx"), names.index("ny"), names.index("nz")
                normals = []
            for row in struct.iter_unpack(fmt, data[offset:offset + size * count]):
                vertices.append((row[ix], row[iy], row[iz]))
                if has_normals:
                    normals.append((row[inx], row[iny], row[inz]))
            offset += size * count
        elif name == "face":
            if len(props) != 1 or props[0][1][0] != "list":
                fail(f"{path}: faces other than one index list are not read")
            _, count_fmt, index_fmt = props[0][1]
            count_size = struct.calcsize("<" + count_fmt)
            index_size = struct.calcsize("<" + index_fmt)
            for _ in range(count):
                (n,) = struct.unpack_from("<" + count_fmt, data, offset)
                offset += count_size
                idx = struct.unpack_from("<%d%s" % (n, index_fmt), data, offset)
                offset += n * index_size
                for k in range(1, n - 1):  # fan-triangulate polygons
                    faces.append((idx[0], idx[k], idx[k + 1]))
        else:
            fail(f"{path}: element '{name}' is not read")
    return vertices, normals, faces


def normalize(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) or 1.0
    return (v[0] / n, v[1] / n, v[2] / n)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def percentile(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, max(0, int(q * (len(s) - 1))))]


def look_at(vertices, args):
    """Eye position and camera axes (right, down, forward) in world coordinates."""
    up = normalize(args.up)
    # Level view direction: the first camera's axis (+z) made horizontal, turned by yaw about up
    # (positive: to the left, as seen from above), then tilted down by pitch.
    ahead = (0.0, 0.0, 1.0)
    level = normalize(tuple(ahead[k] - dot(ahead, up) * up[k] for k in range(3)))
    left = cross(up, level)  # x right, y down, z forward: up x level points left
    yaw, pitch = math.radians(args.yaw), math.radians(args.pitch)
    turned = tuple(level[k] * math.cos(yaw) + left[k] * math.sin(yaw) for k in range(3))
    forward = normalize(tuple(turned[k] * math.cos(pitch) - up[k] * math.sin(pitch) for k in range(3)))
    if args.eye:  # from a given point, looking along forward (a room seen from inside)
        eye = tuple(args.eye[k] + up[k] * args.lift - turned[k] * args.back for k in range(3))
    else:  # orbit: from outside, looking at the middle of the bulk of the mesh
        target = tuple(percentile([v[k] for v in vertices], 0.5) for k in range(3))
        extent = max(percentile([v[k] for v in vertices], 0.95) -
                     percentile([v[k] for v in vertices], 0.05) for k in range(3))
        dist = args.distance * extent
        eye = tuple(target[k] - forward[k] * dist for k in range(3))
    down = (-up[0], -up[1], -up[2])
    right = normalize(cross(down, forward))
    down = cross(forward, right)
    return eye, right, down, forward, up, tuple(-t for t in turned), left


def write_png(path, width, height, rgb_rows):
    """8-bit RGB PNG; each row filtered with whichever of the five PNG filters packs it best."""
    raw = bytearray()
    prev = bytes(width * 3)
    for row in rgb_rows:
        best = None
        for ftype in range(5):
            out = bytearray(len(row))
            for i in range(len(row)):
                a = row[i - 3] if i >= 3 else 0
                b = prev[i]
                c = prev[i - 3] if i >= 3 else 0
                if ftype == 0:
                    p = 0
                elif ftype == 1:
                    p = a
                elif ftype == 2:
                    p = b
                elif ftype == 3:
                    p = (a + b) >> 1
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                out[i] = (row[i] - p) & 0xFF
            score = sum(v if v < 128 else 256 - v for v in out)
            if best is None or score < best[0]:
                best = (score, ftype, out)
        raw.append(best[1])
        raw += best[2]
        prev = row

    def chunk(kind, payload):
        return (struct.pack(">I", len(payload)) + kind + payload +
                struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))

    png = (b"\x89PNG\r\n\x1a\n" +
           chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + chunk(b"IEND", b""))
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(png)
    os.replace(tmp, path)


def parse_colour(text):
    text = text.lstrip("#")
    if len(text) != 6:
        fail(f"colour '{text}' is not RRGGBB")
    return tuple(int(text[i:i + 2], 16) / 255.0 for i in (0, 2, 4))


def render(args):
    vertices, normals, faces = read_ply(args.mesh)
    if not faces:
        fail(f"{args.mesh}: no faces")
    if normals is None:  # area-weighted vertex normals from the faces
        acc = [[0.0, 0.0, 0.0] for _ in vertices]
        for a, b, c in faces:
            pa, pb, pc = vertices[a], vertices[b], vertices[c]
            n = cross((pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]),
                      (pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]))
            for i in (a, b, c):
                acc[i][0] += n[0]
                acc[i][1] += n[1]
                acc[i][2] += n[2]
        normals = [tuple(n) for n in acc]

    eye, right, down, forward, up, toward, left = look_at(vertices, args)
    ss = args.supersample
    width, height = args.width * ss, args.height * ss

    # Camera coordinates of every vertex.
    cam = []
    for v in vertices:
        d = (v[0] - eye[0], v[1] - eye[1], v[2] - eye[2])
        cam.append((dot(d, right), dot(d, down), dot(d, forward)))
    near = 0.05
    visible = [c for c in cam if c[2] > near]
    if not visible:
        fail("the mesh is behind the virtual camera")

    if args.fov:  # a fixed field of view, centred on the view direction
        focal = width / 2 / math.tan(math.radians(args.fov) / 2)
        cx, cy = width / 2, height / 2
    else:
        # Fit the projection to the mesh: the focal length and offset that put the
        # (percentile-trimmed) projected bounding box inside the image with a margin.
        px = [c[0] / c[2] for c in visible]
        py = [c[1] / c[2] for c in visible]
        x0, x1 = percentile(px, args.trim), percentile(px, 1 - args.trim)
        y0, y1 = percentile(py, args.trim), percentile(py, 1 - args.trim)
        usable_w, usable_h = width * (1 - 2 * args.margin), height * (1 - 2 * args.margin)
        focal = min(usable_w / max(x1 - x0, 1e-9), usable_h / max(y1 - y0, 1e-9))
        cx = width / 2 - focal * (x0 + x1) / 2
        cy = height / 2 - focal * (y0 + y1) / 2

    # Lights, set in the world (up, toward the viewer, left) and turned into camera coordinates:
    # a key from above, in front and to the left, a weaker fill from the right. Two-sided: a face
    # lit from behind is shaded as if turned.
    def world_light(u, t, l):
        w = normalize(tuple(u * up[k] + t * toward[k] + l * left[k] for k in range(3)))
        return (dot(w, right), dot(w, down), dot(w, forward))
    key = world_light(0.75, 0.55, 0.35)
    fill = world_light(0.3, 0.5, -0.8)
    top_colour, side_colour = parse_colour(args.colour), parse_colour(args.side_colour)

    zs = sorted(c[2] for c in visible)
    z_near, z_far = zs[int(0.02 * (len(zs) - 1))], zs[int(0.98 * (len(zs) - 1))]

    screen = []
    shade = []
    for c, n in zip(cam, normals):
        n = normalize(n)
        nc = (dot(n, right), dot(n, down), dot(n, forward))
        if nc[2] > 0:  # face the viewer (two-sided lighting)
            nc = (-nc[0], -nc[1], -nc[2])
        lambert = 0.72 * max(0.0, dot(nc, key)) + 0.28 * max(0.0, dot(nc, fill))
        intensity = 0.32 + 0.78 * lambert
        # Depth cue: far surfaces a little dimmer, so the room reads in depth.
        t = min(1.0, max(0.0, (c[2] - z_near) / max(z_far - z_near, 1e-9)))
        intensity *= 1.0 - 0.25 * t
        shade.append(min(1.0, intensity))
        if c[2] > near:
            screen.append((cx + focal * c[0] / c[2], cy + focal * c[1] / c[2], 1.0 / c[2]))
        else:
            screen.append(None)

    inf = -1.0
    zbuf = [inf] * (width * height)  # 1/z, larger is nearer
    ibuf = [0.0] * (width * height)
    tbuf = [0.0] * (width * height)  # 1 on level faces (floor, desk tops), 0 on upright ones
    for a, b, c in faces:
        sa, sb, sc = screen[a], screen[b], screen[c]
        if sa is None or sb is None or sc is None:
            continue
        ax, ay, az = sa
        bx, by, bz = sb
        qx, qy, qz = sc
        area = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
        if area == 0:
            continue
        xmin = max(0, int(math.floor(min(ax, bx, qx))))
        xmax = min(width - 1, int(math.ceil(max(ax, bx, qx))))
        ymin = max(0, int(math.floor(min(ay, by, qy))))
        ymax = min(height - 1, int(math.ceil(max(ay, by, qy))))
        if xmin > xmax or ymin > ymax:
            continue
        inv = 1.0 / area
        ia, ib, ic = shade[a], shade[b], shade[c]
        pa, pb, pc = vertices[a], vertices[b], vertices[c]
        fn = normalize(cross((pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]),
                             (pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2])))
        tint = abs(dot(fn, up)) ** 2
        for y in range(ymin, ymax + 1):
            py_ = y + 0.5
            row = y * width
            for x in range(xmin, xmax + 1):
                px_ = x + 0.5
                w0 = ((bx - px_) * (qy - py_) - (by - py_) * (qx - px_)) * inv
                w1 = ((qx - px_) * (ay - py_) - (qy - py_) * (ax - px_)) * inv
                w2 = 1.0 - w0 - w1
                if w0 < 0 or w1 < 0 or w2 < 0:
                    continue
                z = w0 * az + w1 * bz + w2 * qz
                k = row + x
                if z > zbuf[k]:
                    zbuf[k] = z
                    ibuf[k] = w0 * ia + w1 * ib + w2 * ic
                    tbuf[k] = tint

    # Outline depth edges a little (silhouettes and creases in depth), then downsample.
    bg_top, bg_bottom = parse_colour(args.background), parse_colour(args.background_bottom or args.background)
    left, top, out_w, out_h = 0, 0, args.width, args.height
    if args.crop:  # the window holding the mesh, plus the margin, in output pixels
        cols = [0] * width
        rows_hit = [0] * height
        for y in range(height):
            row = y * width
            for x in range(width):
                if zbuf[row + x] != inf:
                    cols[x] += 1
                    rows_hit[y] += 1
        # Columns and rows with only stray specks (under 0.5% covered) do not widen the window.
        xs = [x for x in range(width) if cols[x] > 0.005 * height]
        ys = [y for y in range(height) if rows_hit[y] > 0.005 * width]
        if xs and ys:
            m = int(args.margin * args.width)
            left = max(0, xs[0] // ss - m)
            top = max(0, ys[0] // ss - m)
            out_w = min(args.width, xs[-1] // ss + 1 + m) - left
            out_h = min(args.height, ys[-1] // ss + 1 + m) - top
    rows = []
    for oy in range(out_h):
        row = bytearray(out_w * 3)
        g = oy / max(out_h - 1, 1)
        bg = tuple(bg_top[k] * (1 - g) + bg_bottom[k] * g for k in range(3))
        for ox in range(out_w):
            r = gg = bb = 0.0
            for sy in range(ss):
                y = (top + oy) * ss + sy
                for sx in range(ss):
                    x = (left + ox) * ss + sx
                    k = y * width + x
                    z = zbuf[k]
                    if z == inf:
                        r += bg[0]
                        gg += bg[1]
                        bb += bg[2]
                        continue
                    i = ibuf[k]
                    # Edge darkening where a neighbour is much farther (or background).
                    edge = 0.0
                    for nk in (k - 1, k + 1, k - width, k + width):
                        if 0 <= nk < len(zbuf):
                            nz = zbuf[nk]
                            if nz == inf or (1.0 / nz - 1.0 / z) > args.edge_m:
                                edge = 1.0
                                break
                    i *= 1.0 - 0.35 * edge
                    t = tbuf[k]
                    r += (top_colour[0] * t + side_colour[0] * (1 - t)) * i
                    gg += (top_colour[1] * t + side_colour[1] * (1 - t)) * i
                    bb += (top_colour[2] * t + side_colour[2] * (1 - t)) * i
            n = ss * ss
            j = ox * 3
            row[j] = min(255, int(r / n * 255 + 0.5))
            row[j + 1] = min(255, int(gg / n * 255 + 0.5))
            row[j + 2] = min(255, int(bb / n * 255 + 0.5))
        rows.append(bytes(row))
    write_png(args.out, out_w, out_h, rows)
    covered = sum(1 for z in zbuf if z != inf) / len(zbuf)
    print(f"render_mesh: {args.out} {out_w}x{out_h}, {len(faces)} triangles, "
          f"{100 * covered:.0f}% of the image covered")


def vector(text):
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3:
        raise argparse.ArgumentTypeError(f"'{text}' is not X,Y,Z")
    return v


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("mesh", help="binary little-endian PLY (scanforge scan --mesh X.ply)")
    p.add_argument("out", help="PNG to write")
    p.add_argument("--width", type=int, default=960)
    p.add_argument("--height", type=int, default=540)
    p.add_argument("--supersample", type=int, default=2, help="samples per pixel per axis")
    p.add_argument("--yaw", type=float, default=0.0,
                   help="degrees turned left about up, from the first camera's view direction")
    p.add_argument("--pitch", type=float, default=20.0, help="degrees looking down from level")
    p.add_argument("--distance", type=float, default=1.2,
                   help="orbit: eye distance from the mesh's centre, in units of the mesh's extent")
    p.add_argument("--eye", type=vector, default=None,
                   help="X,Y,Z: look from this point (world frame, metres) along yaw/pitch instead "
                        "of orbiting the mesh")
    p.add_argument("--lift", type=float, default=0.0, help="with --eye: move the eye up, metres")
    p.add_argument("--back", type=float, default=0.0,
                   help="with --eye: move the eye back against the level view direction, metres")
    p.add_argument("--up", type=vector, default=(0.0, -1.0, 0.0),
                   help="X,Y,Z: the world's up direction in the mesh's frame (default: the first "
                        "camera's up, -y)")
    p.add_argument("--fov", type=float, default=None,
                   help="horizontal field of view in degrees (default: fit the mesh into the image)")
    p.add_argument("--crop", action="store_true",
                   help="crop the image to the mesh plus the margin (with --fov, which does not fit)")
    p.add_argument("--margin", type=float, default=0.03, help="image fraction left free at each border")
    p.add_argument("--trim", type=float, default=0.005,
                   help="share of projected vertices allowed outside the fitted frame on each side")
    p.add_argument("--edge-m", dest="edge_m", type=float, default=0.15,
                   help="depth step (metres) drawn as a darker edge")
    p.add_argument("--colour", default="e3cfa8", help="colour of level surfaces, RRGGBB")
    p.add_argument("--side-colour", dest="side_colour", default="a8b8cc",
                   help="colour of upright surfaces (walls, screens), RRGGBB")
    p.add_argument("--background", default="ffffff", help="background colour at the top, RRGGBB")
    p.add_argument("--background-bottom", dest="background_bottom", default=None,
                   help="background colour at the bottom (default: the same as the top)")
    args = p.parse_args()
    render(args)


if __name__ == "__main__":
    main()
