#!/usr/bin/env python3
"""Writes `assets/models/camp.glb`, the glTF scene `examples/gltf_scene.rs` loads:
a skinned character waving (one animation clip, "Wave"), trees whose crowns are
alpha-masked leaf cards, and textured props (crates, a barrel, a rock, a lantern with a
blended glass). Every vertex and texel is made here, from a fixed seed, with Python's
standard library only, so the file is the project's own (same licence as the crate).

    python3 assets/make_camp.py      # rewrites assets/models/camp.glb
"""

import json
import math
import os
import random
import struct
import zlib

random.seed(7)

# ----------------------------------------------------------------------------- glTF


class Gltf:
    """Accumulates a binary buffer and the glTF JSON that points into it."""

    def __init__(self):
        self.bin = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": "bevy_npr_ssao assets/make_camp.py"},
            "buffers": [],
            "bufferViews": [],
            "accessors": [],
            "images": [],
            "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}],
            "textures": [],
            "materials": [],
            "meshes": [],
            "nodes": [],
            "skins": [],
            "animations": [],
            "scenes": [{"name": "Camp", "nodes": []}],
            "scene": 0,
        }

    def view(self, data, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.bin.extend(data)
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, component=5126, target=None, bounds=False):
        """`values`: a list of tuples (or numbers for SCALAR)."""
        width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[kind]
        fmt = {5126: "f", 5123: "H", 5121: "B"}[component]
        flat = []
        for v in values:
            flat.extend(v if isinstance(v, (tuple, list)) else (v,))
        data = struct.pack("<%d%s" % (len(flat), fmt), *flat)
        accessor = {
            "bufferView": self.view(data, target),
            "componentType": component,
            "count": len(values),
            "type": kind,
        }
        if bounds:
            columns = list(zip(*values))
            accessor["min"] = [min(c) for c in columns]
            accessor["max"] = [max(c) for c in columns]
        self.doc["accessors"].append(accessor)
        return len(self.doc["accessors"]) - 1

    def texture(self, png):
        self.doc["images"].append({"bufferView": self.view(png), "mimeType": "image/png"})
        self.doc["textures"].append({"sampler": 0, "source": len(self.doc["images"]) - 1})
        return len(self.doc["textures"]) - 1

    def material(self, name, color, texture=None, **extra):
        pbr = {"baseColorFactor": list(color), "metallicFactor": 0.0, "roughnessFactor": 0.9}
        if texture is not None:
            pbr["baseColorTexture"] = {"index": texture}
        material = {"name": name, "pbrMetallicRoughness": pbr}
        material.update(extra)
        self.doc["materials"].append(material)
        return len(self.doc["materials"]) - 1

    def primitive(self, mesh, material, skin=None):
        mesh.face_outwards()
        positions, normals, uvs, indices = mesh.positions, mesh.normals, mesh.uvs, mesh.indices
        attributes = {
            "POSITION": self.accessor(positions, "VEC3", target=34962, bounds=True),
            "NORMAL": self.accessor(normals, "VEC3", target=34962),
            "TEXCOORD_0": self.accessor(uvs, "VEC2", target=34962),
        }
        if skin is not None:
            attributes["JOINTS_0"] = self.accessor(mesh.joints, "VEC4", 5121, 34962)
            attributes["WEIGHTS_0"] = self.accessor(mesh.weights, "VEC4", target=34962)
        return {
            "attributes": attributes,
            "indices": self.accessor(indices, "SCALAR", 5123, 34963),
            "material": material,
        }

    def mesh(self, name, primitives):
        self.doc["meshes"].append({"name": name, "primitives": primitives})
        return len(self.doc["meshes"]) - 1

    def node(self, name, parent=None, **fields):
        node = {"name": name}
        node.update(fields)
        self.doc["nodes"].append(node)
        index = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(index)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(index)
        return index

    def glb(self):
        self.doc["buffers"].append({"byteLength": len(self.bin)})
        text = json.dumps(self.doc, separators=(",", ":")).encode()
        text += b" " * (-len(text) % 4)
        binary = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        body = struct.pack("<I4s", len(text), b"JSON") + text
        body += struct.pack("<I4s", len(binary), b"BIN\0") + binary
        return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


# ----------------------------------------------------------------------------- PNG


def png(width, height, pixel):
    """An RGBA PNG; `pixel(x, y)` returns four bytes' values."""
    rows = bytearray()
    for y in range(height):
        rows.append(0)
        for x in range(width):
            rows.extend(max(0, min(255, int(c))) for c in pixel(x, y))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(bytes(rows), 9)) + chunk(b"IEND", b"")


def value_noise(size, cells, seed):
    rng = random.Random(seed)
    grid = [[rng.random() for _ in range(cells)] for _ in range(cells)]

    def at(x, y):
        gx, gy = x / size * cells, y / size * cells
        x0, y0 = int(gx) % cells, int(gy) % cells
        x1, y1 = (x0 + 1) % cells, (y0 + 1) % cells
        fx, fy = gx - int(gx), gy - int(gy)
        fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
        top = grid[y0][x0] * (1 - fx) + grid[y0][x1] * fx
        bottom = grid[y1][x0] * (1 - fx) + grid[y1][x1] * fx
        return top * (1 - fy) + bottom * fy

    return at


def grass_texture():
    coarse, fine = value_noise(64, 4, 1), value_noise(64, 16, 2)
    return png(64, 64, lambda x, y: (
        90 + 60 * coarse(x, y) - 30 * fine(x, y),
        150 + 70 * coarse(x, y) - 40 * fine(x, y),
        60 + 20 * fine(x, y),
        255,
    ))


def bark_texture():
    stripes = value_noise(64, 8, 3)
    return png(64, 64, lambda x, y: (
        (95 - 45 * stripes(x, y * 0.15)),
        (65 - 35 * stripes(x, y * 0.15)),
        (40 - 20 * stripes(x, y * 0.15)),
        255,
    ))


def leaf_texture():
    """Leaves on transparency: each texel inside a leaf ellipse is opaque."""
    size = 128
    rng = random.Random(4)
    leaves = []
    for _ in range(14):
        cx, cy = rng.uniform(20, 108), rng.uniform(20, 108)
        angle = rng.uniform(0, math.pi)
        leaves.append((cx, cy, math.cos(angle), math.sin(angle), rng.uniform(0.75, 1.1)))

    def pixel(x, y):
        for cx, cy, c, s, shade in leaves:
            dx, dy = x - cx, y - cy
            u, v = dx * c + dy * s, -dx * s + dy * c
            if (u / 22) ** 2 + (v / 10) ** 2 < 1:
                vein = 0.8 if abs(v) < 1.2 else 1.0
                return (60 * shade * vein, 150 * shade * vein, 50 * shade * vein, 255)
        return (40, 110, 40, 0)

    return png(size, size, pixel)


def crate_texture():
    grain = value_noise(64, 16, 5)

    def pixel(x, y):
        border = x < 6 or x > 57 or y < 6 or y > 57
        seam = (y % 16) in (0, 1)
        diagonal = abs(x - y) < 4
        dark = 0.55 if border or diagonal else (0.7 if seam else 1.0)
        g = 0.85 + 0.15 * grain(x * 0.3, y)
        return (200 * dark * g, 150 * dark * g, 90 * dark * g, 255)

    return png(64, 64, pixel)


def barrel_texture():
    def pixel(x, y):
        hoop = (y % 32) in range(4, 9)
        stave = 0.8 if x % 8 == 0 else 1.0
        if hoop:
            return (70, 70, 75, 255)
        return (150 * stave, 95 * stave, 55 * stave, 255)

    return png(64, 64, pixel)


def tunic_texture():
    def pixel(x, y):
        stripe = (y // 8) % 2 == 0
        return (60, 90, 190, 255) if stripe else (235, 225, 200, 255)

    return png(32, 32, pixel)


# ----------------------------------------------------------------------------- meshes


class Mesh:
    def __init__(self):
        self.positions, self.normals, self.uvs, self.indices = [], [], [], []
        self.joints, self.weights = [], []

    def vertex(self, p, n, uv, joints=(0, 0, 0, 0), weights=(1, 0, 0, 0)):
        self.positions.append(tuple(p))
        length = math.sqrt(sum(c * c for c in n)) or 1.0
        self.normals.append(tuple(c / length for c in n))
        self.uvs.append(tuple(uv))
        # A joint without weight is joint 0, as the glTF validator asks.
        self.joints.append(tuple(j if w > 0 else 0 for j, w in zip(joints, weights)))
        self.weights.append(tuple(weights))
        return len(self.positions) - 1

    def face_outwards(self):
        """Winds every triangle counter-clockwise seen from the side its vertex normals
        point to (glTF's front faces), whatever order the grids made."""
        fixed = []
        for i in range(0, len(self.indices), 3):
            a, b, c = self.indices[i:i + 3]
            pa, pb, pc = self.positions[a], self.positions[b], self.positions[c]
            e1 = [pb[k] - pa[k] for k in range(3)]
            e2 = [pc[k] - pa[k] for k in range(3)]
            n = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
            average = [self.normals[a][k] + self.normals[b][k] + self.normals[c][k] for k in range(3)]
            if sum(n[k] * average[k] for k in range(3)) < 0:
                b, c = c, b
            fixed.extend((a, b, c))
        self.indices = fixed

    def grid(self, rows, columns, at):
        """A (rows+1) x (columns+1) grid of vertices from `at(u, v)` -> vertex args,
        triangulated counter-clockwise seen from the normal's side."""
        base = len(self.positions)
        for i in range(rows + 1):
            for j in range(columns + 1):
                self.vertex(*at(j / columns, i / rows))
        for i in range(rows):
            for j in range(columns):
                a = base + i * (columns + 1) + j
                b, c, d = a + 1, a + columns + 1, a + columns + 2
                self.indices.extend((a, c, b, b, c, d))


def plane(size, repeat):
    m = Mesh()
    h = size / 2
    m.grid(1, 1, lambda u, v: ((-h + size * u, 0, -h + size * v), (0, 1, 0), (u * repeat, v * repeat)))
    return m


def lathe(profile, segments, uv_v=lambda t: t, skin=None):
    """A surface of revolution around +Y; `profile(t)` gives (radius, y) for t in [0, 1].
    `skin(y)` gives (joints, weights)."""
    m = Mesh()

    def at(u, t):
        r, y = profile(t)
        # The normal from the profile's slope.
        dt = 1e-3
        r2, y2 = profile(min(1.0, t + dt))
        r1, y1 = profile(max(0.0, t - dt))
        dr, dy = r2 - r1, y2 - y1
        angle = 2 * math.pi * u
        c, s = math.cos(angle), math.sin(angle)
        normal = (dy * c, -dr, dy * s)
        joints, weights = skin(y) if skin else ((0, 0, 0, 0), (1, 0, 0, 0))
        return (r * c, y, r * s), normal, (u, uv_v(t)), joints, weights

    m.grid(24, segments, lambda u, v: at(u, v))
    return m


def disc(radius, y, segments=16):
    """A disc facing up at height `y` (a barrel's lid)."""
    m = Mesh()
    centre = m.vertex((0, y, 0), (0, 1, 0), (0.5, 0.5))
    for i in range(segments + 1):
        angle = 2 * math.pi * i / segments
        c, s = math.cos(angle), math.sin(angle)
        m.vertex((radius * c, y, radius * s), (0, 1, 0), (0.5 + 0.5 * c, 0.5 + 0.5 * s))
    for i in range(segments):
        m.indices.extend((centre, centre + 1 + i, centre + 2 + i))
    return m


def box(size, uv_scale=1.0):
    m = Mesh()
    h = [s / 2 for s in size]
    for axis in range(3):
        for sign in (1, -1):
            n = [0, 0, 0]
            n[axis] = sign
            a, b = (axis + 1) % 3, (axis + 2) % 3
            if sign < 0:
                a, b = b, a

            def at(u, v, axis=axis, sign=sign, a=a, b=b, n=tuple(n)):
                p = [0, 0, 0]
                p[axis] = sign * h[axis]
                p[a] = (u * 2 - 1) * h[a]
                p[b] = (v * 2 - 1) * h[b]
                return p, n, (u * uv_scale, v * uv_scale)

            m.grid(1, 1, at)
    return m


def rock(radius, seed):
    rng = random.Random(seed)
    bumps = [(rng.gauss(0, 1), rng.gauss(0, 1), rng.gauss(0, 1), rng.uniform(0.1, 0.25)) for _ in range(6)]

    def displaced(d):
        x, y, z = d
        r = 1.0
        for bx, by, bz, amount in bumps:
            length = math.sqrt(bx * bx + by * by + bz * bz)
            r += amount * max(0.0, (x * bx + y * by + z * bz) / length) ** 3
        return r * radius

    m = Mesh()

    def at(u, v):
        theta, phi = 2 * math.pi * u, math.pi * v
        d = (math.sin(phi) * math.cos(theta), math.cos(phi), math.sin(phi) * math.sin(theta))
        r = displaced(d)
        return (d[0] * r, max(d[1] * r * 0.7, -0.05), d[2] * r), d, (u, v)

    m.grid(16, 24, at)
    # Recompute normals from the faces (the bumps bend the sphere's).
    normals = [[0.0, 0.0, 0.0] for _ in m.positions]
    for i in range(0, len(m.indices), 3):
        a, b, c = (m.positions[m.indices[i + k]] for k in range(3))
        e1 = [b[k] - a[k] for k in range(3)]
        e2 = [c[k] - a[k] for k in range(3)]
        n = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
        for k in range(3):
            for axis in range(3):
                normals[m.indices[i + k]][axis] += n[axis]
    # Where the faces cancel (the squashed poles), the sphere's own normal; and every
    # normal outwards, whichever way the grid wound the faces.
    def outwards(n, old, p):
        length = math.sqrt(sum(x * x for x in n))
        if length < 1e-6:
            return old
        n = tuple(c / length for c in n)
        return n if sum(n[k] * old[k] for k in range(3)) > 0 else tuple(-c for c in n)

    m.normals = [outwards(n, old, p) for n, old, p in zip(normals, m.normals, m.positions)]
    return m


def leaf_cards(count, radius, centre, seed):
    """Crossed quads scattered over a crown: each card shows the leaf texture."""
    rng = random.Random(seed)
    m = Mesh()
    for _ in range(count):
        d = [rng.gauss(0, 1) for _ in range(3)]
        length = math.sqrt(sum(c * c for c in d))
        d = [c / length for c in d]
        d[1] = abs(d[1]) * 0.8 + 0.1
        c = [centre[k] + d[k] * radius * rng.uniform(0.5, 1.0) for k in range(3)]
        angle = rng.uniform(0, math.pi)
        tilt = rng.uniform(-0.6, 0.6)
        a = (math.cos(angle), tilt, math.sin(angle))
        b = (-math.sin(angle) * math.sin(tilt), math.cos(tilt), math.cos(angle) * math.sin(tilt))
        n = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
        # Normals lean outwards from the crown, as foliage shading usually does.
        n = tuple(n[k] * 0.4 + d[k] for k in range(3))
        s = rng.uniform(0.45, 0.65)
        m.grid(1, 1, lambda u, v: (
            tuple(c[k] + (u - 0.5) * s * a[k] + (v - 0.5) * s * b[k] for k in range(3)),
            n,
            (u, 1 - v),
        ))
    return m


# ----------------------------------------------------------------------------- the character

# Joints: (name, parent index, translation relative to the parent).
JOINTS = [
    ("Hips", None, (0.0, 0.45, 0.0)),
    ("Spine", 0, (0.0, 0.3, 0.0)),
    ("Head", 1, (0.0, 0.42, 0.0)),
    ("Shoulder.L", 1, (0.22, 0.2, 0.0)),
    ("Elbow.L", 3, (0.26, 0.0, 0.0)),
    ("Shoulder.R", 1, (-0.22, 0.2, 0.0)),
    ("Elbow.R", 5, (-0.26, 0.0, 0.0)),
]


def joint_position(index):
    x = y = z = 0.0
    while index is not None:
        _, parent, (tx, ty, tz) = JOINTS[index]
        x, y, z = x + tx, y + ty, z + tz
        index = parent
    return x, y, z


def smooth(a, b, t):
    t = max(0.0, min(1.0, (t - a) / (b - a)))
    return t * t * (3 - 2 * t)


def body_skin(y):
    """Hips below the waist, spine above it, head at the neck, blended across."""
    to_spine = smooth(0.6, 0.9, y)
    to_head = smooth(1.1, 1.2, y)
    weights = [(1 - to_spine), to_spine * (1 - to_head), to_head]
    return (0, 1, 2, 0), (weights[0], weights[1], weights[2], 0.0)


def character_body():
    def profile(t):
        y = 0.05 + t * 1.1
        # A pear-shaped tunic narrowing to the neck.
        r = 0.05 + 0.25 * math.sin(math.pi * min(1.0, t * 1.05)) ** 0.6 * (1 - 0.35 * t)
        return r, y

    return lathe(profile, 20, uv_v=lambda t: t * 3, skin=body_skin)


def character_skin():
    """The head (a sphere on the head joint) and both arms (tubes along x)."""
    m = Mesh()
    head = joint_position(2)

    def head_at(u, v):
        theta, phi = 2 * math.pi * u, math.pi * v
        d = (math.sin(phi) * math.cos(theta), math.cos(phi), math.sin(phi) * math.sin(theta))
        r = 0.17
        return (head[0] + d[0] * r, head[1] + 0.1 + d[1] * r, head[2] + d[2] * r), d, (u, v), (2, 0, 0, 0), (1, 0, 0, 0)

    m.grid(12, 16, head_at)
    for shoulder, elbow, side in ((3, 4, 1.0), (5, 6, -1.0)):
        start = joint_position(shoulder)

        def arm_at(u, v, start=start, shoulder=shoulder, elbow=elbow, side=side):
            length = 0.5
            x = start[0] + side * length * u
            angle = 2 * math.pi * v * side
            r = 0.06 * (1 - 0.3 * u)
            to_elbow = smooth(0.4, 0.6, u)
            return (
                (x, start[1] + r * math.cos(angle), start[2] + r * math.sin(angle)),
                (0, math.cos(angle), math.sin(angle)),
                (u, v),
                (shoulder, elbow, 0, 0),
                (1 - to_elbow, to_elbow, 0, 0),
            )

        m.grid(10, 8, arm_at)
    return m


def quat(axis, degrees):
    half = math.radians(degrees) / 2
    s = math.sin(half)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(half))


# ----------------------------------------------------------------------------- the scene


def build():
    g = Gltf()
    grass = g.material("Grass", (1, 1, 1, 1), g.texture(grass_texture()))
    bark = g.material("Bark", (1, 1, 1, 1), g.texture(bark_texture()))
    leaves = g.material(
        "Leaves", (1, 1, 1, 1), g.texture(leaf_texture()), alphaMode="MASK", alphaCutoff=0.5, doubleSided=True
    )
    crate = g.material("Crate", (1, 1, 1, 1), g.texture(crate_texture()))
    barrel = g.material("Barrel", (1, 1, 1, 1), g.texture(barrel_texture()))
    stone = g.material("Stone", (0.55, 0.55, 0.58, 1))
    glass = g.material("Glass", (0.7, 0.9, 1.0, 0.35), alphaMode="BLEND")
    flame = g.material("Flame", (1.0, 0.8, 0.3, 1), emissiveFactor=[1.0, 0.6, 0.1],
                       extensions={"KHR_materials_unlit": {}})
    g.doc["extensionsUsed"] = ["KHR_materials_unlit"]
    tunic = g.material("Tunic", (1, 1, 1, 1), g.texture(tunic_texture()))
    skin_material = g.material("Skin", (0.95, 0.75, 0.6, 1))

    ground = g.mesh("Ground", [g.primitive(plane(30.0, 15.0), grass)])
    trunk = g.mesh("Trunk", [g.primitive(
        lathe(lambda t: (0.2 - 0.09 * t, 2.0 * t), 12, uv_v=lambda t: t * 2), bark)])
    crown = g.mesh("Crown", [g.primitive(leaf_cards(70, 0.9, (0, 2.1, 0), 11), leaves)])
    crate_mesh = g.mesh("Crate", [g.primitive(box((0.6, 0.6, 0.6)), crate)])
    barrel_mesh = g.mesh("Barrel", [
        g.primitive(lathe(lambda t: (0.26 + 0.05 * math.sin(math.pi * t), 0.8 * t), 16), barrel),
        g.primitive(disc(0.26, 0.8), barrel),
    ])
    rock_mesh = g.mesh("Rock", [g.primitive(rock(0.45, 21), stone)])
    lantern = g.mesh("Lantern", [
        g.primitive(box((0.18, 0.26, 0.18)), glass),
    ])
    flame_mesh = g.mesh("Flame", [g.primitive(box((0.06, 0.1, 0.06)), flame)])

    g.node("Ground", mesh=ground)
    for i, (x, z, scale) in enumerate(((-2.6, -1.8, 1.0), (2.4, -2.4, 1.2), (-0.6, -3.4, 0.9))):
        tree = g.node("Tree.%d" % i, translation=[x, 0, z], scale=[scale] * 3)
        g.node("Trunk.%d" % i, tree, mesh=trunk)
        g.node("Crown.%d" % i, tree, mesh=crown)
    g.node("Crate.0", mesh=crate_mesh, translation=[1.5, 0.3, 0.2], rotation=list(quat((0, 1, 0), 20)))
    g.node("Crate.1", mesh=crate_mesh, translation=[1.6, 0.9, 0.25], rotation=list(quat((0, 1, 0), -15)))
    g.node("Barrel", mesh=barrel_mesh, translation=[2.3, 0, 0.9])
    g.node("Rock", mesh=rock_mesh, translation=[-1.6, 0, 0.8])
    lamp = g.node("Lantern", translation=[1.55, 1.33, 0.25])
    g.node("Glass", lamp, mesh=lantern)
    g.node("Flame", lamp, mesh=flame_mesh)

    # The character: joints under a root node, the skinned mesh beside them.
    root = g.node("Character", translation=[0.0, 0.0, 0.4], rotation=list(quat((0, 1, 0), 20)))
    nodes = []
    for name, parent, translation in JOINTS:
        nodes.append(g.node(name, root if parent is None else nodes[parent], translation=list(translation)))
    inverse_bind = []
    for index in range(len(JOINTS)):
        x, y, z = joint_position(index)
        inverse_bind.append((1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -x, -y, -z, 1))
    g.doc["skins"].append({
        "name": "Character",
        "joints": nodes,
        "skeleton": nodes[0],
        "inverseBindMatrices": g.accessor(inverse_bind, "MAT4"),
    })
    body = g.mesh("Character", [
        g.primitive(character_body(), tunic, skin=0),
        g.primitive(character_skin(), skin_material, skin=0),
    ])
    # A skinned mesh's node is a root: its joints place it, not its parents.
    g.node("Character.Mesh", mesh=body, skin=0)

    # "Wave": the right arm raised and waving, the body swaying, the head nodding.
    times = [i * 0.25 for i in range(9)]
    tracks = {
        "Shoulder.R": [quat((0, 0, 1), -(60 + 15 * math.sin(2 * math.pi * t / 2))) for t in times],
        "Elbow.R": [quat((0, 0, 1), -(35 + 30 * math.sin(2 * math.pi * t))) for t in times],
        "Shoulder.L": [quat((0, 0, 1), -(-55 + 5 * math.sin(2 * math.pi * t / 2))) for t in times],
        "Spine": [quat((0, 0, 1), 8 * math.sin(2 * math.pi * t / 2)) for t in times],
        "Head": [quat((1, 0, 0), 10 * math.sin(2 * math.pi * t)) for t in times],
    }
    time_accessor = g.accessor(times, "SCALAR")
    g.doc["accessors"][time_accessor]["min"] = [times[0]]
    g.doc["accessors"][time_accessor]["max"] = [times[-1]]
    samplers, channels = [], []
    for name, rotations in tracks.items():
        node = nodes[[j[0] for j in JOINTS].index(name)]
        samplers.append({"input": time_accessor, "output": g.accessor(rotations, "VEC4"), "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": "rotation"}})
    g.doc["animations"].append({"name": "Wave", "samplers": samplers, "channels": channels})
    return g.glb()


if __name__ == "__main__":
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "models", "camp.glb")
    with open(out, "wb") as f:
        f.write(build())
    print("wrote", out, os.path.getsize(out), "bytes")
