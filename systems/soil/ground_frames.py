"""The ground under each foot for the compiled soil kernels: the height map's height and normal
(`models.ground.height_map`'s bilinear interpolant, compiled), the soil patch a foot is in
(`models.ground.soil_patches`), and each foot's contact frame, in which the kernels evaluate the
flat law unchanged.

A foot at world point p (the kinematics' lowest point of its sphere, radius rho, moved to the
sphere's point along the local normal: p_c = p + rho (e_z - n)) meets the surface point s = (x, y,
z(x, y)) below or above it with unit normal n. Its contact frame C has axes t1 (world x projected
onto the tangent plane), t2 = n x t1 and n; R_WC = [t1 t2 n]. In C:
- the position is (t1 . p_c, t2 . p_c, n . (p_c - s)): the third, -d, is the penetration along the
  normal (d > 0: in the soil), the first two are tangent coordinates;
- the velocity is R_WC^T v_WF; the anchor a (world x, y) becomes a point on the foot's tangent
  plane, and its tangent coordinates (t1 . a, t2 . a);
- the implicit step's mobility terms are rotated block by block: W_C = R^T W R and the free
  drift R^T (J M^-1 B u + J M^-1 (tau_g - C v)) (R = blockdiag(R_WC of each foot)).
The kernel's forces (in C) are rotated back to world, the anchors it moved (tangent coordinates)
are put back on the tangent plane and written as world x, y. On the flat map (z = 0, n = e_z)
every step is the identity; without a map (meta[0] == 0) the kernels skip this module (and stay
bit for bit what they were).

Arrays: grid (ny x nx) and meta [has_map, x0, y0, res, nx, ny] (HeightMap.kernel_arrays), rects
(P x 4, SoilPatches.kernel_rects), frames (4 x 12: t1, t2, n, s per foot), world (4 x 6: the
world p, v per foot, kept to restore `out`), depth (4 x 2: d, d_dot along the normal).
"""

import math

import numpy as np

from locosoil.systems.multibody.serial_leg import CHAIN_WIDTH, FlushStaleCallers

try:  # numba is the `fast` extra; without it these are plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

FRAME_FIELDS = 12  # per foot in `frames`: t1, t2, n, s
ABSENT = -1.0  # a law row of this value: a region of the other soil family (its own system's)


def NoMap():
    """(grid, meta, rects) of no map: flat at z = 0, one soil, the kernels' fast path."""
    return np.zeros((1, 1)), np.zeros(6), np.array([[1.0, -1.0, 1.0, -1.0]])


@njit(cache=True)
def ground_point(grid, meta, x, y):
    """(z (m), n_x, n_y, n_z) of the height map at (x, y); flat at 0 without a map."""
    if meta[0] == 0.0:
        return 0.0, 0.0, 0.0, 1.0
    x0, y0, res = meta[1], meta[2], meta[3]
    nx, ny = int(meta[4]), int(meta[5])
    u, v = (x - x0) / res, (y - y0) / res
    gu = 1.0 if 0.0 <= u <= nx - 1 else 0.0  # beyond the grid: level at the edge's height
    gv = 1.0 if 0.0 <= v <= ny - 1 else 0.0
    u = min(max(u, 0.0), nx - 1.0)
    v = min(max(v, 0.0), ny - 1.0)
    i = min(int(math.floor(u)), max(nx - 2, 0))
    j = min(int(math.floor(v)), max(ny - 2, 0))
    i1, j1 = min(i + 1, nx - 1), min(j + 1, ny - 1)
    fu, fv = u - i, v - j
    z00, z10, z01, z11 = grid[j, i], grid[j, i1], grid[j1, i], grid[j1, i1]
    z = (1.0 - fu) * (1.0 - fv) * z00 + fu * (1.0 - fv) * z10 + (1.0 - fu) * fv * z01 + fu * fv * z11
    gx = ((1.0 - fv) * (z10 - z00) + fv * (z11 - z01)) / res * gu
    gy = ((1.0 - fu) * (z01 - z00) + fu * (z11 - z10)) / res * gv
    s = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
    return z, -gx * s, -gy * s, s


@njit(cache=True)
def soil_index(rects, x, y):
    """0: the scenario's terrain; k: the k-th patch (1-based), the last that holds (x, y)."""
    k = 0
    for r in range(rects.shape[0]):
        if rects[r, 0] <= x <= rects[r, 1] and rects[r, 2] <= y <= rects[r, 3]:
            k = r + 1
    return k


@njit(cache=True)
def contact_frames(out, chain, grid, meta, frames, depth):
    """Each foot's contact frame into `frames` and its (d, d_dot) along the normal into `depth`,
    from the world kinematics in out[:, 3:9] (see the module docstring)."""
    for i in range(4):
        rho = chain[i, CHAIN_WIDTH - 1]
        x, y = out[i, 3], out[i, 4]
        z, n0, n1, n2 = ground_point(grid, meta, x, y)
        # t1: world x in the tangent plane; t2 = n x t1
        a0, a1, a2 = 1.0 - n0 * n0, -n0 * n1, -n0 * n2
        s = 1.0 / math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        a0, a1, a2 = a0 * s, a1 * s, a2 * s
        b0, b1, b2 = n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0
        f = frames[i]
        f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8] = a0, a1, a2, b0, b1, b2, n0, n1, n2
        f[9], f[10], f[11] = x, y, z
        pz = out[i, 5] + rho * (1.0 - n2)
        px, py = x - rho * n0, y - rho * n1
        depth[i, 0] = -(n0 * (px - x) + n1 * (py - y) + n2 * (pz - z))
        depth[i, 1] = -(n0 * out[i, 6] + n1 * out[i, 7] + n2 * out[i, 8])


@njit(cache=True)
def to_local(out, anchors, stride, offset, chain, grid, meta, frames, world, depth, local_anchors):
    """out[:, 3:9] into each foot's contact frame (the world values kept in `world`), the anchors
    (world x, y at anchors[stride i + offset], [.. + 1]) into local_anchors (a copy of `anchors`
    with those two in tangent coordinates); fills frames and depth."""
    contact_frames(out, chain, grid, meta, frames, depth)
    local_anchors[:] = anchors
    for i in range(4):
        f = frames[i]
        rho = chain[i, CHAIN_WIDTH - 1]
        for k in range(6):
            world[i, k] = out[i, 3 + k]
        px, py, pz = out[i, 3] - rho * f[6], out[i, 4] - rho * f[7], out[i, 5] + rho * (1.0 - f[8])
        out[i, 3] = f[0] * px + f[1] * py + f[2] * pz
        out[i, 4] = f[3] * px + f[4] * py + f[5] * pz
        out[i, 5] = -depth[i, 0]
        vx, vy, vz = world[i, 3], world[i, 4], world[i, 5]
        out[i, 6] = f[0] * vx + f[1] * vy + f[2] * vz
        out[i, 7] = f[3] * vx + f[4] * vy + f[5] * vz
        out[i, 8] = f[6] * vx + f[7] * vy + f[8] * vz
        # The anchor on the foot's tangent plane: z from the plane through s with normal n.
        o = stride * i + offset
        ax, ay = anchors[o], anchors[o + 1]
        az = f[11] - (f[6] * (ax - f[9]) + f[7] * (ay - f[10])) / f[8]
        local_anchors[o] = f[0] * ax + f[1] * ay + f[2] * az
        local_anchors[o + 1] = f[3] * ax + f[4] * ay + f[5] * az


@njit(cache=True)
def to_world(out, frames, world, anchors_out, stride, offset):
    """Back from the contact frames: the forces out[:, 0:3] rotated to world, out[:, 3:9] restored
    from `world`, the anchors' tangent coordinates in anchors_out put back on the tangent plane as
    world x, y."""
    for i in range(4):
        f = frames[i]
        c0, c1, c2 = out[i, 0], out[i, 1], out[i, 2]
        out[i, 0] = c0 * f[0] + c1 * f[3] + c2 * f[6]
        out[i, 1] = c0 * f[1] + c1 * f[4] + c2 * f[7]
        out[i, 2] = c0 * f[2] + c1 * f[5] + c2 * f[8]
        for k in range(6):
            out[i, 3 + k] = world[i, k]
        o = stride * i + offset
        sx, sy, sz = f[9], f[10], f[11]
        da = anchors_out[o] - (f[0] * sx + f[1] * sy + f[2] * sz)
        db = anchors_out[o + 1] - (f[3] * sx + f[4] * sy + f[5] * sz)
        anchors_out[o] = sx + da * f[0] + db * f[3]
        anchors_out[o + 1] = sy + da * f[1] + db * f[4]


@njit(cache=True)
def mobility_to_local(mob, frames, act, mob_local):
    """The implicit step's mobility terms (soil_kernel's flat layout) in the feet's contact frames,
    for the actuation `act` of this step: W_C = R^T W R, and the free drift folded into one
    vector, R^T (J M^-1 B act + J M^-1 (tau_g - C v)), in the drift's slot with the J M^-1 B slot
    zeroed (what the solve reads: u_free = u + h (J M^-1 B act + drift)); the rest copied."""
    na = act.shape[0]
    oB, o0 = 1 + 144, 1 + 144 + 12 * na
    mob_local[:] = mob
    T = np.empty((3, 3))
    for bi in range(4):
        fi = frames[bi]
        for bj in range(4):
            fj = frames[bj]
            for a in range(3):  # T = W_ij R_j
                r = 1 + 12 * (3 * bi + a) + 3 * bj
                for c in range(3):
                    T[a, c] = mob[r] * fj[3 * c] + mob[r + 1] * fj[3 * c + 1] + mob[r + 2] * fj[3 * c + 2]
            for a in range(3):  # R_i^T T
                r = 1 + 12 * (3 * bi + a) + 3 * bj
                for c in range(3):
                    mob_local[r + c] = fi[3 * a] * T[0, c] + fi[3 * a + 1] * T[1, c] + fi[3 * a + 2] * T[2, c]
    drift = np.empty(12)
    for r in range(12):
        acc = mob[o0 + r]
        for c in range(na):
            acc += mob[oB + r * na + c] * act[c]
        drift[r] = acc
    for r in range(12 * na):
        mob_local[oB + r] = 0.0
    for bi in range(4):
        f = frames[bi]
        for a in range(3):
            mob_local[o0 + 3 * bi + a] = (f[3 * a] * drift[3 * bi] + f[3 * a + 1] * drift[3 * bi + 1]
                                          + f[3 * a + 2] * drift[3 * bi + 2])


@njit(cache=True)
def keep_entry_soil(depth, entry, soil, entry_out):
    """A foot in the soil (depth[i, 0] > 0) keeps the soil it entered (entry[i] >= 0: its index in
    the laws), whatever patch its point has moved over since: a stance foot that slides across a
    patch's edge is still in the hole it made in the first soil, and the second one's law, from
    its own surface, would take the whole depth as new penetration (measured: a rear foot 25 mm
    deep in dry sand slid back 2 cm over the edge into gravel and was thrown out, 0.16 m in 5 ms).
    `soil` holds each foot's patch by position on entry and its soil on return; entry_out the
    entries after this step (-1: out of the soil). Both soil families' kernels run this on the
    same kinematics, so they agree on which of them holds each foot."""
    for i in range(4):
        if depth[i, 0] > 0.0:
            if entry[i] >= 0.0:
                soil[i] = int(entry[i])
            entry_out[i] = float(soil[i])
        else:
            entry_out[i] = -1.0


@njit(cache=True)
def enter_frames(out, anchors, stride, offset, rects, chain, grid, meta, implicit, mob, act, entry, entry_out,
                 soil, frames, world, depth):
    """A kernel's preamble after the feet's world kinematics: each foot's soil into `soil` (see
    `keep_entry_soil`: the patch it entered the soil in, `entry`, while it stays in; else the
    patch it is over), the entries after this step into `entry_out`; with a map, out[:, 3:9], the
    anchors and the mobility terms into the feet's contact frames (`to_local`,
    `mobility_to_local`: frames and world filled); without one, the depth is -p_z and world's x,
    y the feet's. Returns (the anchors, the mobility terms) to use."""
    for i in range(4):
        soil[i] = soil_index(rects, out[i, 3], out[i, 4])
    if meta[0] == 0.0:
        for i in range(4):
            depth[i, 0], depth[i, 1] = -out[i, 5], -out[i, 8]
            world[i, 0], world[i, 1] = out[i, 3], out[i, 4]
        keep_entry_soil(depth, entry, soil, entry_out)
        return anchors, mob
    local_anchors = np.empty(anchors.shape[0])
    to_local(out, anchors, stride, offset, chain, grid, meta, frames, world, depth, local_anchors)
    keep_entry_soil(depth, entry, soil, entry_out)
    if not implicit:
        return local_anchors, mob
    mob_local = np.empty(mob.shape[0])
    mobility_to_local(mob, frames, act, mob_local)
    return local_anchors, mob_local


@njit(cache=True)
def touch_anchors(out, chain, grid, meta, anchors, stride, offset):
    """Each foot's anchor (world x, y at anchors[stride i + offset], [.. + 1]) where its contact
    point p_c projects onto its tangent plane along the normal, p_c + d n: what an airborne foot's
    anchor follows, and where the initialization puts every foot's."""
    frames = np.empty((4, FRAME_FIELDS))
    depth = np.empty((4, 2))
    contact_frames(out, chain, grid, meta, frames, depth)
    for i in range(4):
        f = frames[i]
        rho, d = chain[i, CHAIN_WIDTH - 1], depth[i, 0]
        anchors[stride * i + offset] = out[i, 3] + (d - rho) * f[6]
        anchors[stride * i + offset + 1] = out[i, 4] + (d - rho) * f[7]


FlushStaleCallers(contact_frames, to_local, touch_anchors, enter_frames)  # CHAIN_WIDTH is compiled in


class KernelGround:
    """A scene's ground as the soil kernels read it: the height map (None: flat at z = 0, the
    kernels' unrotated path), the soil patches and each patch's law (SoilLaw or BekkerLaw; None: a
    patch of the other family, which its own system serves)."""

    def __init__(self, height_map=None, patches=None, patch_laws=()):
        from locosoil.models.ground.soil_patches import SoilPatches

        self.height_map = height_map
        self.patches = patches if patches is not None else SoilPatches()
        self.patch_laws = tuple(patch_laws)
        if len(self.patch_laws) != len(self.patches.patches):
            raise ValueError("one law per soil patch")

    @property
    def mapped(self) -> bool:
        return self.height_map is not None

    def arrays(self, law, law_row):
        """(laws, rects, grid, meta) for the kernels: `laws` has the row `law_row(l)` of the
        terrain's law `law` (row 0) and of each patch's (row k); of None, ABSENT."""
        rows = [None if x is None else law_row(x) for x in (law, *self.patch_laws)]
        width = len(next(r for r in rows if r is not None))
        laws = np.array([np.full(width, ABSENT) if r is None else r for r in rows], float)
        grid, meta, rects = NoMap()
        if self.height_map is not None:
            grid, meta = self.height_map.kernel_arrays()
        if self.patches.patches:
            rects = self.patches.kernel_rects()
        return laws, rects, grid, meta
