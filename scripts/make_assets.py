#!/usr/bin/env python3
"""Writes the shipped mesh assets into scenes/assets/ (issue 22, docs/raytrace-notes.md "Objects").

Simple low-poly vehicles and buildings, in glTF 2.0 (.glb, .gltf with a base64 data: buffer)
and OBJ (+ .mtl), with base colours and two small facade textures (PNG written here with
zlib + struct). Python 3 standard library only; deterministic: running it twice writes the
same bytes. Usage: scripts/make_assets.py [OUT_DIR] (default: scenes/assets next to this
script's parent).

Conventions of every asset:
  - modelled in warpcheck's axes (x east = the vehicle's forward / the building's width,
    y north, z up, metres), origin at the centre of the footprint on the ground (z = 0);
  - written y-up (glTF's rule, up_axis "y" in a scene: file (x, y, z) = model (x, z, -y)),
    except ground.obj, written z-up (up_axis "z") to exercise both;
  - base colours are linear RGB (glTF baseColorFactor; OBJ Kd, which warpcheck reads as linear);
    textures are 8-bit sRGB PNGs;
  - outward-facing counter-clockwise triangles; no bottom faces (they stand on the ground).
"""
import base64
import json
import math
import os
import struct
import sys
import zlib


# ---- Geometry ---------------------------------------------------------------------------------

class Model:
    """Triangles grouped by material; positions in model axes (z up)."""

    def __init__(self, name):
        self.name = name
        self.materials = {}   # name -> {"rgb": (r, g, b), "texture": file or None}
        self.parts = {}       # material -> {"positions": [], "uvs": [], "triangles": []}

    def material(self, name, rgb, texture=None):
        self.materials[name] = {"rgb": tuple(rgb), "texture": texture}
        self.parts.setdefault(name, {"positions": [], "uvs": [], "triangles": []})

    def polygon(self, material, points, uvs=None):
        """A convex planar polygon (counter-clockwise seen from outside), fanned into triangles."""
        part = self.parts[material]
        base = len(part["positions"])
        for k, p in enumerate(points):
            part["positions"].append(tuple(float(c) for c in p))
            part["uvs"].append(tuple(uvs[k]) if uvs else (0.0, 0.0))
        for k in range(1, len(points) - 1):
            part["triangles"].append((base, base + k, base + k + 1))

    def box(self, material, x0, x1, y0, y1, z0, z1, top=True, bottom=False, wall_uv=None):
        """An axis-aligned box; `wall_uv` = (metres per u, metres per v) maps the four walls
        with v = 0 at the top edge (the image's top row)."""
        def wall(a, b, length):
            pts = [(a[0], a[1], z0), (b[0], b[1], z0), (b[0], b[1], z1), (a[0], a[1], z1)]
            uv = None
            if wall_uv:
                su, sv = wall_uv
                h = (z1 - z0) / sv
                uv = [(0.0, h), (length / su, h), (length / su, 0.0), (0.0, 0.0)]
            self.polygon(material, pts, uv)
        wall((x0, y0), (x1, y0), x1 - x0)  # south
        wall((x1, y0), (x1, y1), y1 - y0)  # east
        wall((x1, y1), (x0, y1), x1 - x0)  # north
        wall((x0, y1), (x0, y0), y1 - y0)  # west
        if top:
            self.polygon(material, [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)])
        if bottom:
            self.polygon(material, [(x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0)])

    def wheel(self, material, cx, cy, cz, radius, width, segments=12):
        """A closed cylinder with its axis along y (a wheel of a vehicle facing +x); `segments`
        a multiple of 4, so that a vertex touches the ground at cz - radius."""
        ring = [(cx + radius * math.cos(2 * math.pi * k / segments),
                 cz + radius * math.sin(2 * math.pi * k / segments)) for k in range(segments)]
        ya, yb = cy - width / 2, cy + width / 2
        for k in range(segments):
            (xa, za), (xb, zb) = ring[k], ring[(k + 1) % segments]
            self.polygon(material, [(xa, ya, za), (xb, ya, zb), (xb, yb, zb), (xa, yb, za)][::-1])
        self.polygon(material, [(x, ya, z) for x, z in ring][::-1])  # faces -y
        self.polygon(material, [(x, yb, z) for x, z in ring])        # faces +y

    def gable_roof(self, material, gable_material, x0, x1, y0, y1, z_eave, z_ridge, overhang=0.4):
        """A pitched roof with its ridge along x over the footprint, and its two gable walls."""
        ym = (y0 + y1) / 2
        xo0, xo1 = x0 - overhang, x1 + overhang
        # The slopes extend past the walls by `overhang`, dropping at the roof's pitch.
        drop = overhang * (z_ridge - z_eave) / (ym - y0)
        yo0, yo1, zo = y0 - overhang, y1 + overhang, z_eave - drop
        self.polygon(material, [(xo0, yo0, zo), (xo1, yo0, zo), (xo1, ym, z_ridge), (xo0, ym, z_ridge)])
        self.polygon(material, [(xo1, yo1, zo), (xo0, yo1, zo), (xo0, ym, z_ridge), (xo1, ym, z_ridge)])
        # The gables (a slope is one surface: a ray hits it from either side).
        self.polygon(gable_material, [(x1, y0, z_eave), (x1, y1, z_eave), (x1, ym, z_ridge)])
        self.polygon(gable_material, [(x0, y1, z_eave), (x0, y0, z_eave), (x0, ym, z_ridge)])


def to_y_up(p):
    """Model (x, y, z), z up, to the y-up file point that warpcheck places back at it."""
    x, y, z = p
    return (x, z, -y)


# ---- Writers ----------------------------------------------------------------------------------

def fmt(v):
    """Shortest round-trip decimal of a float32 (so OBJ and glTF hold the same values)."""
    f = struct.unpack("<f", struct.pack("<f", v))[0]
    for digits in range(1, 10):
        s = "%.*g" % (digits, f)
        if struct.unpack("<f", struct.pack("<f", float(s)))[0] == f:
            return "0" if s == "-0" else s
    return repr(f)


def write_obj(model, out_dir, up="y"):
    """model.obj + model.mtl; vt holds OBJ's v (0 at the image's bottom) = 1 - glTF's v."""
    conv = to_y_up if up == "y" else (lambda p: p)
    lines = ["# %s: written by scripts/make_assets.py (%s up, metres)" % (model.name, up),
             "mtllib %s.mtl" % model.name]
    faces, offset = [], 0
    vlines, vtlines = [], []
    for mat in model.parts:
        part = model.parts[mat]
        if not part["triangles"]:
            continue
        textured = model.materials[mat]["texture"] is not None
        for p, t in zip(part["positions"], part["uvs"]):
            vlines.append("v %s %s %s" % tuple(fmt(c) for c in conv(p)))
            vtlines.append("vt %s %s" % (fmt(t[0]), fmt(1.0 - t[1])))
        faces.append("usemtl %s" % mat)
        for tri in part["triangles"]:
            if textured:
                faces.append("f " + " ".join("%d/%d" % (offset + i + 1, offset + i + 1) for i in tri))
            else:
                faces.append("f " + " ".join("%d" % (offset + i + 1) for i in tri))
        offset += len(part["positions"])
    text = "\n".join(lines + vlines + vtlines + faces) + "\n"
    mtl = ["# %s materials: Kd is linear RGB" % model.name]
    for mat, m in model.materials.items():
        mtl.append("newmtl %s" % mat)
        mtl.append("Kd %s %s %s" % tuple(fmt(c) for c in m["rgb"]))
        if m["texture"]:
            mtl.append("map_Kd %s" % m["texture"])
    write(os.path.join(out_dir, model.name + ".obj"), text.encode())
    write(os.path.join(out_dir, model.name + ".mtl"), ("\n".join(mtl) + "\n").encode())


def gltf_document(model, images):
    """The glTF JSON and its binary buffer: one primitive per material (positions, UVs when
    textured, uint16/uint32 indices); `images` maps a texture file to its PNG bytes (embedded
    in the buffer) or None (referenced by URI)."""
    buffer = bytearray()
    views, accessors, primitives, materials, textures, image_list = [], [], [], [], [], []
    texture_index = {}

    def add_view(data, target=None):
        while len(buffer) % 4:
            buffer.append(0)
        view = {"buffer": 0, "byteOffset": len(buffer), "byteLength": len(data)}
        if target:
            view["target"] = target
        buffer.extend(data)
        views.append(view)
        return len(views) - 1

    for mat in model.parts:
        part = model.parts[mat]
        if not part["triangles"]:
            continue
        m = model.materials[mat]
        pbr = {"baseColorFactor": [round(c, 6) for c in m["rgb"]] + [1.0],
               "metallicFactor": 0.0, "roughnessFactor": 1.0}
        if m["texture"]:
            if m["texture"] not in texture_index:
                png = images.get(m["texture"])
                if png is None:
                    image_list.append({"uri": m["texture"]})
                else:
                    image_list.append({"bufferView": add_view(png), "mimeType": "image/png"})
                textures.append({"source": len(image_list) - 1})
                texture_index[m["texture"]] = len(textures) - 1
            pbr["baseColorTexture"] = {"index": texture_index[m["texture"]]}
        materials.append({"name": mat, "pbrMetallicRoughness": pbr})
        pos = [to_y_up(p) for p in part["positions"]]
        lo = [min(p[a] for p in pos) for a in range(3)]
        hi = [max(p[a] for p in pos) for a in range(3)]
        data = b"".join(struct.pack("<3f", *p) for p in pos)
        accessors.append({"bufferView": add_view(data, 34962), "componentType": 5126,
                          "count": len(pos), "type": "VEC3",
                          "min": [struct.unpack("<f", struct.pack("<f", v))[0] for v in lo],
                          "max": [struct.unpack("<f", struct.pack("<f", v))[0] for v in hi]})
        attributes = {"POSITION": len(accessors) - 1}
        if m["texture"]:
            data = b"".join(struct.pack("<2f", *t) for t in part["uvs"])
            accessors.append({"bufferView": add_view(data, 34962), "componentType": 5126,
                              "count": len(part["uvs"]), "type": "VEC2"})
            attributes["TEXCOORD_0"] = len(accessors) - 1
        flat = [i for tri in part["triangles"] for i in tri]
        wide = len(pos) > 65535
        data = struct.pack("<%d%s" % (len(flat), "I" if wide else "H"), *flat)
        accessors.append({"bufferView": add_view(data, 34963),
                          "componentType": 5125 if wide else 5123,
                          "count": len(flat), "type": "SCALAR"})
        primitives.append({"attributes": attributes, "indices": len(accessors) - 1,
                           "material": len(materials) - 1})
    while len(buffer) % 4:
        buffer.append(0)
    doc = {"asset": {"version": "2.0", "generator": "warpcheck scripts/make_assets.py"},
           "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"name": model.name, "mesh": 0}],
           "meshes": [{"name": model.name, "primitives": primitives}],
           "materials": materials, "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(buffer)}]}
    if textures:
        doc["textures"] = textures
        doc["images"] = image_list
    return doc, bytes(buffer)


def write_glb(model, out_dir, pngs):
    """model.glb, textures embedded."""
    doc, buffer = gltf_document(model, {t: pngs[t] for t in pngs})
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(buffer))
    glb += struct.pack("<II", len(text), 0x4E4F534A) + text
    glb += struct.pack("<II", len(buffer), 0x004E4942) + buffer
    write(os.path.join(out_dir, model.name + ".glb"), glb)


def write_gltf(model, out_dir):
    """model.gltf with the buffer as a base64 data: URI, textures as files next to it."""
    doc, buffer = gltf_document(model, {})
    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(buffer).decode())
    write(os.path.join(out_dir, model.name + ".gltf"),
          (json.dumps(doc, indent=1) + "\n").encode())


def png_rgb(width, height, pixel):
    """An 8-bit RGB PNG; pixel(i, j) -> (r, g, b) codes, row j = 0 at the top."""
    raw = b"".join(b"\x00" + bytes(c for i in range(width) for c in pixel(i, j))
                   for j in range(height))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


# ---- The assets -------------------------------------------------------------------------------

def facade_house(i, j):
    """32 x 32 texels = one 4 m x 3 m bay of a house wall: plaster, a window with a frame."""
    plaster, frame, glass = (214, 200, 170), (245, 245, 240), (70, 92, 120)
    if 9 <= i <= 22 and 6 <= j <= 23:
        if 11 <= i <= 20 and 8 <= j <= 21 and i != 15 and i != 16 and j != 14:
            return glass
        return frame
    return plaster


def facade_office(i, j):
    """32 x 32 texels = one 4 m x 3 m bay of an office wall: a glass band and a concrete sill."""
    concrete, mullion, glass = (168, 168, 160), (60, 62, 66), (84, 120, 150)
    if j < 7 or j > 27:
        return concrete
    if i % 16 in (0, 1):
        return mullion
    # A slight vertical gradient so the glass is not one flat colour.
    return tuple(max(0, c - (j - 7)) for c in glass)


def car(name, body_rgb, length=4.2, width=1.8):
    m = Model(name)
    m.material("paint", body_rgb)
    m.material("glass", (0.03, 0.05, 0.08))
    m.material("tyre", (0.02, 0.02, 0.02))
    hl, hw = length / 2, width / 2
    m.box("paint", -hl, hl, -hw, hw, 0.3, 0.95)
    m.box("glass", -hl * 0.45, hl * 0.35, -hw * 0.92, hw * 0.92, 0.95, 1.45)
    for x in (-hl * 0.65, hl * 0.65):
        for y in (-hw + 0.12, hw - 0.12):
            m.wheel("tyre", x, y, 0.34, 0.34, 0.24)
    return m


def van(name):
    m = Model(name)
    m.material("paint", (0.80, 0.80, 0.78))
    m.material("glass", (0.03, 0.05, 0.08))
    m.material("stripe", (0.05, 0.20, 0.55))
    m.material("tyre", (0.02, 0.02, 0.02))
    m.box("paint", -2.5, 1.7, -1.0, 1.0, 0.35, 2.4)
    m.box("stripe", -2.51, 1.71, -1.01, 1.01, 0.35, 0.65, top=False)  # a band just outside
    m.box("glass", 1.7, 2.5, -0.95, 0.95, 0.35, 1.9)
    for x in (-1.7, 1.8):
        for y in (-0.85, 0.85):
            m.wheel("tyre", x, y, 0.36, 0.36, 0.26)
    return m


def truck(name):
    m = Model(name)
    m.material("cab", (0.60, 0.10, 0.05))
    m.material("cargo", (0.72, 0.70, 0.62))
    m.material("glass", (0.03, 0.05, 0.08))
    m.material("chassis", (0.05, 0.05, 0.05))
    m.material("tyre", (0.02, 0.02, 0.02))
    m.box("chassis", -4.0, 4.0, -1.1, 1.1, 0.6, 0.9)
    m.box("cab", 2.0, 4.0, -1.2, 1.2, 0.9, 2.6)
    m.box("glass", 3.2, 4.05, -1.1, 1.1, 1.9, 2.5)
    m.box("cargo", -4.0, 1.8, -1.25, 1.25, 0.9, 3.6)
    for x in (-3.0, -1.8, 3.0):
        for y in (-0.95, 0.95):
            m.wheel("tyre", x, y, 0.5, 0.5, 0.35, 16)
    return m


def house(name, length=10.0, depth=8.0, eave=6.0, ridge=9.0):
    m = Model(name)
    m.material("wall", (1.0, 1.0, 1.0), "facade_house.png")
    m.material("gable", (0.66, 0.58, 0.45))
    m.material("roof", (0.33, 0.10, 0.06))
    hl, hd = length / 2, depth / 2
    m.box("wall", -hl, hl, -hd, hd, 0.0, eave, top=False, wall_uv=(4.0, 3.0))
    m.gable_roof("roof", "gable", -hl, hl, -hd, hd, eave, ridge)
    return m


def shed(name):
    m = Model(name)
    m.material("boards", (0.30, 0.17, 0.08))
    m.material("roof", (0.12, 0.12, 0.13))
    m.box("boards", -3.0, 3.0, -2.0, 2.0, 0.0, 2.6)
    m.gable_roof("roof", "boards", -3.0, 3.0, -2.0, 2.0, 2.6, 3.8, overhang=0.25)
    return m


def tower(name, side=16.0, height=30.0):
    m = Model(name)
    m.material("facade", (1.0, 1.0, 1.0), "facade_office.png")
    m.material("roof", (0.25, 0.25, 0.24))
    h = side / 2
    m.box("facade", -h, h, -h, h, 0.0, height, top=False, wall_uv=(4.0, 3.0))
    # A roof slab with a parapet edge, and a plant room.
    m.box("roof", -h - 0.2, h + 0.2, -h - 0.2, h + 0.2, height, height + 0.6, bottom=True)
    m.box("roof", -3.0, 3.0, -2.0, 2.0, height + 0.6, height + 3.6)
    return m


def shop(name):
    m = Model(name)
    m.material("wall", (0.55, 0.50, 0.42))
    m.material("awning", (0.10, 0.35, 0.20))
    m.material("window", (0.05, 0.08, 0.10))
    m.material("roof", (0.20, 0.20, 0.20))
    m.box("wall", -10.0, 10.0, -6.0, 6.0, 0.0, 5.0, top=False)
    m.box("roof", -10.2, 10.2, -6.2, 6.2, 5.0, 5.4, bottom=True)
    m.box("window", -8.0, 8.0, -6.05, -5.95, 0.8, 3.0)   # shop window along the south wall
    m.box("awning", -9.0, 9.0, -7.5, -6.0, 3.2, 3.4)
    return m


def ground(name, size=400.0, roads=(100.0, 200.0, 300.0), road_width=10.0):
    """Grass blocks and asphalt roads tiling [0, size]^2 without overlap (no z-fighting)."""
    m = Model(name)
    m.material("grass", (0.10, 0.22, 0.05))
    m.material("asphalt", (0.045, 0.045, 0.05))
    cuts = [0.0]
    for r in roads:
        cuts += [r - road_width / 2, r + road_width / 2]
    cuts.append(size)
    road = [False] + [k % 2 == 1 for k in range(1, len(cuts) - 2)] + [False]
    for a in range(len(cuts) - 1):
        for b in range(len(cuts) - 1):
            x0, x1, y0, y1 = cuts[a], cuts[a + 1], cuts[b], cuts[b + 1]
            mat = "asphalt" if road[a] or road[b] else "grass"
            m.polygon(mat, [(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)])
    return m


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "scenes", "assets")
    os.makedirs(out, exist_ok=True)
    pngs = {"facade_house.png": png_rgb(32, 32, facade_house),
            "facade_office.png": png_rgb(32, 32, facade_office)}
    for file, data in pngs.items():
        write(os.path.join(out, file), data)
    write_glb(car("car", (0.55, 0.03, 0.02)), out, pngs)
    write_glb(car("car_blue", (0.03, 0.10, 0.45)), out, pngs)
    write_glb(truck("truck"), out, pngs)
    write_obj(van("van"), out)
    write_obj(house("house"), out)
    write_glb(house("house_big", 14.0, 10.0, 9.0, 13.0), out, pngs)
    write_gltf(tower("tower"), out)
    write_gltf(shed("shed"), out)
    write_glb(shop("shop"), out, pngs)
    write_obj(ground("ground"), out, up="z")


if __name__ == "__main__":
    main()
