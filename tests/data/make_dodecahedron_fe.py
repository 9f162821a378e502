#!/usr/bin/env python3
"""Writes dodecahedron_organoidchaste.fe: a 12-cell closed monolayer (every cell a pentagonal
prism between a dodecahedron of radius 1 and one of radius 1.6), laid out as OrganoidChaste's
MonolayerVertexMeshSurfaceEvolverWriter lays out its files: 6 significant digits, tabs,
polygonal faces with tension, color, facetype and faceid, the lumen as a last body without a
volume. Apical tension 0.8, basal 1.2, lateral 1 (written once per face)."""
import itertools, math

phi = (1 + 5 ** 0.5) / 2
ico = []
for a, b in itertools.product([-1, 1], repeat=2):
    ico += [(0, a, b * phi), (a, b * phi, 0), (b * phi, 0, a)]
faces = [t for t in itertools.combinations(range(12), 3)
         if all(abs(math.dist(ico[i], ico[j]) - 2) < 1e-9 for i, j in itertools.combinations(t, 2))]
def norm(p):
    r = math.sqrt(sum(c * c for c in p)); return tuple(c / r for c in p)
def cross(a, b):
    return (a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0])
dirs = [norm(tuple(sum(ico[i][k] for i in f) / 3 for k in range(3))) for f in faces]  # 20
cells = []
for c in range(12):
    n = norm(ico[c])
    ring = [k for k, f in enumerate(faces) if c in f]
    u = norm(cross(n, (0.3, 0.5, 0.7)))
    w = cross(n, u)
    ring.sort(key=lambda k: math.atan2(sum(dirs[k][i]*w[i] for i in range(3)), sum(dirs[k][i]*u[i] for i in range(3))))
    cells.append(ring)  # counter-clockwise seen from outside
RA, RB = 1.0, 1.6
pts = [tuple(RA * c for c in d) for d in dirs] + [tuple(RB * c for c in d) for d in dirs]
edges, emap = [], {}
def edge(a, b):
    if (a, b) in emap: return emap[(a, b)]
    if (b, a) in emap: return -emap[(b, a)]
    edges.append((a, b)); emap[(a, b)] = len(edges); return len(edges)
polys = []  # (vertex loop, tension, type) ; type 0 apical 1 basal 2 lateral
body = [[] for _ in range(12)]
lumen = []
for c, ring in enumerate(cells):
    polys.append((list(reversed(ring)), 0.8, 0)); body[c].append(len(polys)); lumen.append(-len(polys))
    polys.append(([20 + j for j in ring], 1.2, 1)); body[c].append(len(polys))
seen = {}
for c, ring in enumerate(cells):
    for i in range(5):
        j, k = ring[i], ring[(i + 1) % 5]
        if (k, j) in seen:
            body[c].append(-seen[(k, j)]); continue
        polys.append(([j, k, 20 + k, 20 + j], 1.0, 2)); seen[(j, k)] = len(polys); body[c].append(len(polys))
def volume(c):
    v = 0.0
    for f in body[c]:
        loop, s = polys[abs(f) - 1][0], (1 if f > 0 else -1)
        p = [pts[i] for i in loop]
        m = tuple(sum(q[k] for q in p) / len(p) for k in range(3))
        for i in range(len(p)):
            a, b = p[i], p[(i + 1) % len(p)]
            v += s * sum(m[k] * cross(a, b)[k] for k in range(3)) / 6
    return v
g = lambda x: f"{x:.6g}"
out = ["// Surface Evolver starting conditions created with Chaste ", "// (hand-made test file in OrganoidChaste's layout)", "",
       "define facet attribute facetype integer", "define facet attribute faceid integer", "", "vertices"]
out += [f"{i+1}\t" + "\t".join(g(c) for c in p) for i, p in enumerate(pts)]
out += ["", "edges"]
face_edges = [[edge(loop[i], loop[(i + 1) % len(loop)]) for i in range(len(loop))] for loop, _, _ in polys]
out += [f"{i+1}\t{a+1}\t{b+1}" for i, (a, b) in enumerate(edges)]
out += ["", "faces"]
for i, ((loop, t, ty), es) in enumerate(zip(polys, face_edges)):
    out.append(f"{i+1}\t" + "\t".join(str(e) for e in es) + f"\ttension\t{g(t)}\tcolor\t{ty+1}\tfacetype\t{ty}\tfaceid\t{i}")
out += ["", "bodies"]
out += [f"{c+1}\t" + "\t".join(str(f) for f in body[c]) + f"\tvolume\t{g(volume(c))}" for c in range(12)]
out.append("13\t" + "\t".join(str(f) for f in lumen))
open(__file__.replace("make_dodecahedron_fe.py", "dodecahedron_organoidchaste.fe"), "w").write("\n".join(out) + "\n\n")
