#!/usr/bin/env python3
"""Writes assets/meshes/gate_scan.obj: a stand-in for a scanned window frame (four bars, the
same as scenes/window.toml's parts) with small deterministic noise on every vertex, so that
scenes/segment.toml has a raw mesh to segment in `tapom view`. Run from the repository root."""

import random

# (centre, size) of the four bars, metres
BARS = [
    ((0.55, 0.0, 0.675), (0.05, 0.5, 0.05)),
    ((0.55, 0.0, 0.225), (0.05, 0.5, 0.05)),
    ((0.55, 0.225, 0.45), (0.05, 0.05, 0.4)),
    ((0.55, -0.225, 0.45), (0.05, 0.05, 0.4)),
]
N = 6  # cells per face edge
NOISE = 0.002

rng = random.Random(7)
verts, faces = [], []
for centre, size in BARS:
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, w = (axis + 1) % 3, (axis + 2) % 3
            base = len(verts)
            for i in range(N + 1):
                for j in range(N + 1):
                    p = [0.0, 0.0, 0.0]
                    p[axis] = centre[axis] + sign * size[axis] / 2
                    p[u] = centre[u] + (i / N - 0.5) * size[u]
                    p[w] = centre[w] + (j / N - 0.5) * size[w]
                    verts.append([c + rng.uniform(-NOISE, NOISE) for c in p])
            for i in range(N):
                for j in range(N):
                    a = base + i * (N + 1) + j
                    b, c, d = a + N + 1, a + 1, a + N + 2
                    if sign > 0:
                        faces += [(a, b, c), (c, b, d)]
                    else:
                        faces += [(a, c, b), (c, d, b)]

with open("assets/meshes/gate_scan.obj", "w") as f:
    f.write("# synthetic scan of a window frame (scripts/make_scan_mesh.py)\n")
    for v in verts:
        f.write("v %.5f %.5f %.5f\n" % tuple(v))
    for a, b, c in faces:
        f.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))
print(f"{len(verts)} vertices, {len(faces)} triangles")
