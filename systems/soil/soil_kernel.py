"""The soil's per-step kernel: the feet's kinematics, the law (eq. 3 / eq. 4 with the anchor
spring-damper and Coulomb's cap) and the implicit step, on plain arrays, compiled by numba when
it is installed (the `fast` extra; `cache=True`, so a process compiles it once per machine) and
run as plain Python otherwise. SoilContactForce calls it once per plant step; its plain-Python
reference (SoilContactForce's `_CalcSolution`, which also runs on AutoDiffXd) must agree with it
to 1e-12 (tests/test_soil_system.py).

Layout of the arguments (LEG_NAMES order, 4 feet):
- x: plant state [q (25); v (24)]; act: actuation (na); anchors: [a_x, a_y, slip] per foot (12);
- entry: per foot the law row of the soil it entered (-1: out of the soil;
  `ground_frames.keep_entry_soil`), entry_out the same after the step (4 each);
- chain, qi, vi: the legs as serial chains (systems/multibody/serial_leg.py: any robot's three
  revolute joints per leg, from the plant's joint origins and axes), and their indices into q, v;
- laws: one row per soil, [K_N, damping, n, nonlinear (0/1), K_H, B_H, mu] (SoilLaw's fields):
  row 0 the scenario's terrain, row k the ground's k-th patch; each foot takes the row of the patch
  it entered the soil in (`ground_frames.soil_index` over `rects` at its entry); a row of -1 (ground_frames.ABSENT) is a
  region of the other soil family (a Bekker patch, whose system is BekkerSoilForce): a foot there
  is out of this law's soil, its anchor following it as in the air;
- rects, grid, meta: the ground (`systems.soil.ground_frames`): with a height map (meta[0] = 1)
  each foot's law is evaluated in its contact frame (normal along the surface normal, shear in the
  tangent plane); without one (`NoMap()`) the ground is z = 0 and nothing is rotated;
- mob: the implicit scheme's mobility terms as SoilContactForce stores them, flat:
  [valid, W (12 x 12), J M^-1 B (12 x na), J M^-1 (tau_g - C v) (12)], row-major.
Outputs are written into `out` (4 x 9: force (N, world), p_WF (m), v_WF (m/s) per foot),
`slipping` (4), `tau` (nv: the generalized force J^T f of the feet's forces), `anchors_out`
(the anchors after the step) and `depth` (4 x 2: the penetration d (m) along the surface normal
and its rate (m/s)); they may be views of Drake's state vectors (no copies).
"""

import numpy as np

# Called by their own names: numba calls a dispatcher bound to another global name through a
# first-class function object, measured 6x slower (soil_step 16 us against 4 us).
from locosoil.systems.multibody import floating_tree
from locosoil.systems.multibody.floating_tree import feet_mobility_terms
from locosoil.systems.multibody.serial_leg import FlushStaleCallers, serial_foot_kinematics, serial_generalized_force
from locosoil.systems.soil import ground_frames
from locosoil.systems.soil.ground_frames import FRAME_FIELDS, enter_frames, to_world

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


BRANCH_SPEED = 1e-3  # m/s: a foot ending its step slower keeps the start's branch (<= B x 1 mm/s: 14 N on gravel)


@njit(cache=True)
def _normal(law, d, d_dot, loading):
    """(f_z, df/dd, df/dd_dot) of eq. 3 / eq. 4 for d > 0 on the branch `loading` (the damper
    acts) or withdrawing (spring only) (soil_law.normal_force and normal_force_derivatives, in
    one)."""
    K, damping, n, nonlinear = law[0], law[1], law[2], law[3] != 0.0
    dd = max(d, 1e-6)
    if n == 1.0:
        dn, ddn = d, 1.0
    else:
        dn, ddn = d**n, n * dd ** (n - 1.0)
    spring = K * dn
    k = K * ddn
    if not loading:
        return spring, k, 0.0
    if nonlinear:
        return spring + damping * dn * d_dot, k + damping * ddn * d_dot, damping * dn
    return spring + damping * d_dot, k, damping


# Eq. 4's Newton passes at most (measured on 200 landings at 0-1 m/s on gravel: 1-7 solves a step,
# median 5, the start's pass included)
NEWTON_PASSES = 12
NEWTON_TOL = 1e-9  # N per N of force (and 1e-9 N): two passes this close end the iteration


@njit(cache=True)
def _start_row(law, out, anchors, i, h, loading, F0, G, rhs):
    """Foot i's rows of the implicit solve, the law linearized at the step's start (p, u):
    F0, G = h dF/dp + dF/du and rhs = F0 - (dF/du) u."""
    KH, BH = law[4], law[5]
    gh = -h * KH - BH
    px, py, pz, ux, uy, uz = out[i, 3], out[i, 4], out[i, 5], out[i, 6], out[i, 7], out[i, 8]
    fz, k, b = _normal(law, -pz, -uz, loading)
    fx = -KH * (px - anchors[3 * i]) - BH * ux
    fy = -KH * (py - anchors[3 * i + 1]) - BH * uy
    F0[3 * i], F0[3 * i + 1], F0[3 * i + 2] = fx, fy, fz
    G[3 * i], G[3 * i + 1], G[3 * i + 2] = gh, gh, -h * k - b
    rhs[3 * i], rhs[3 * i + 1], rhs[3 * i + 2] = fx + BH * ux, fy + BH * uy, fz + b * uz


@njit(cache=True)
def newton_row(law, out, anchors, i, h, loading, u_end, F0, G, rhs):
    """Foot i's rows linearized where the last pass ended, (p + h u_e, u_e) with u_e = u_end[3i:3i+3]:
    F(p+, u+) ~ F_e + G (u+ - u_e), so rhs = F_e - G u_e (the shear rows, linear, come out as
    `_start_row`'s). A foot that the pass takes out of the soil has no force there."""
    KH, BH = law[4], law[5]
    gh = -h * KH - BH
    uxe, uye, uze = u_end[3 * i], u_end[3 * i + 1], u_end[3 * i + 2]
    d = -(out[i, 5] + h * uze)
    fz, k, b = _normal(law, d, -uze, loading) if d > 0.0 else (0.0, 0.0, 0.0)
    fx = -KH * (out[i, 3] + h * uxe - anchors[3 * i]) - BH * uxe
    fy = -KH * (out[i, 4] + h * uye - anchors[3 * i + 1]) - BH * uye
    gz = -h * k - b
    F0[3 * i], F0[3 * i + 1], F0[3 * i + 2] = fx, fy, fz
    G[3 * i], G[3 * i + 1], G[3 * i + 2] = gh, gh, gz
    rhs[3 * i], rhs[3 * i + 1], rhs[3 * i + 2] = fx - gh * uxe, fy - gh * uye, fz - gz * uze


@njit(cache=True)
def forces_converged(out, f_last):
    """Whether this pass's forces (out[:, 0:3]) are within NEWTON_TOL of the last pass's (12)."""
    for r in range(12):
        f = out[r // 3, r % 3]
        if abs(f - f_last[r]) > NEWTON_TOL * (1.0 + abs(f)):
            return False
    return True


@njit(cache=True)
def _solve(A, b):
    """x with A x = b by Gaussian elimination with partial pivoting (A, b copied); ok = False
    when A is singular."""
    n = b.shape[0]
    M = A.copy()
    y = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if M[p, k] == 0.0:
            return y, False
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            y[k], y[p] = y[p], y[k]
        for i in range(k + 1, n):
            f = M[i, k] / M[k, k]
            if f != 0.0:
                for j in range(k, n):
                    M[i, j] -= f * M[k, j]
                y[i] -= f * y[k]
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for j in range(i + 1, n):
            acc -= M[i, j] * y[j]
        y[i] = acc / M[i, i]
    return y, True


@njit(cache=True)
def cap_in_solve(out, active, soil, laws, sliding, slide):
    """Eq. 4's passes: each foot in contact whose shear came out beyond its cone, mu f_z, slides
    from the next pass on (sliding, slide: see solve_sliding_forces), along this pass's shear.
    Returns whether a foot was added. (Eq. 3's single pass caps after the solve, as before: its
    goldens hold; on eq. 4's stiff damper the uncapped shear of a landing foot pulled its normal
    force below zero through W and released it, to land 20-30 kN one step later.)"""
    added = False
    for i in range(4):
        if active[i] and not sliding[i]:
            fx, fy, fz = out[i, 0], out[i, 1], out[i, 2]
            cap = laws[soil[i], 6] * max(fz, 0.0)
            n2 = fx * fx + fy * fy
            if n2 > cap * cap and n2 > 0.0:
                r = laws[soil[i], 6] / n2**0.5
                sliding[i] = True
                slide[3 * i], slide[3 * i + 1] = fx * r, fy * r
                added = True
    return added


@njit(cache=True)
def soil_step(x, nq, act, anchors, entry, chain, qi, vi, laws, rects, grid, meta, h, implicit, mob, out, slipping,
              tau, anchors_out, entry_out, depth):
    """One evaluation of the soil force at state x (see the module docstring): fills out,
    slipping, tau, anchors_out and depth; returns how many feet in the soil the solve released."""
    R = serial_foot_kinematics(x, nq, chain, qi, vi, out)
    soil = np.zeros(4, np.int64)
    mapped = meta[0] != 0.0  # each foot in its contact frame (ground_frames); the law below is the flat one
    frames = np.empty((4 if mapped else 0, FRAME_FIELDS))
    world = np.empty((4, 6))
    anchors, mob = enter_frames(out, anchors, 3, 0, rects, chain, grid, meta, implicit, mob, act, entry, entry_out,
                                soil, frames, world, depth)
    F0 = np.zeros(12)
    G = np.zeros(12)
    rhs = np.zeros(12)
    u_end = np.zeros(12)
    kh = np.zeros(4)
    contact = np.zeros(4, np.bool_)
    loading = np.zeros(4, np.bool_)
    for i in range(4):
        slipping[i] = False
        kh[i] = laws[soil[i], 4]  # < 0: another family's region
        contact[i] = out[i, 5] < 0.0 and kh[i] > 0.0
        loading[i] = out[i, 8] < 0.0  # the start's branch: the damper acts while the foot goes in
    # The implicit step evaluates the damper's branch where the step ends: a foot that the solve
    # stops (or reverses) is re-solved on the other branch (the law is monotone in d_dot, so its
    # end-of-step equation has one solution, on one branch or at the kink). On the start's branch,
    # a lightly loaded foot on a stiff, damped soil chattered at the Nyquist rate. Eq. 4 is not
    # linear in d: its feet are then re-solved by Newton's method on f = F(p+, u+), each pass
    # linearizing the law where the last one ended (`newton_row`).
    nonlinear = False
    for i in range(4):
        if contact[i] and (laws[soil[i], 2] != 1.0 or laws[soil[i], 3] != 0.0):
            nonlinear = True
    f_last = np.zeros(12)
    sliding = np.zeros(4, np.bool_)
    slide = np.zeros(12)
    passes = 3 + (NEWTON_PASSES if nonlinear else 0)
    for it in range(passes):
        for i in range(4):
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            if contact[i]:
                law = laws[soil[i]]
                if it == 0 or (law[2] == 1.0 and law[3] == 0.0):
                    _start_row(law, out, anchors, i, h, loading[i], F0, G, rhs)
                else:
                    newton_row(law, out, anchors, i, h, loading[i], u_end, F0, G, rhs)
        active = solve_sliding_forces(out, contact, F0, G, rhs, mob, act, h, implicit, u_end, sliding, slide)
        if not implicit:
            break
        switched = False
        for i in range(4):
            if active[i] and abs(u_end[3 * i + 2]) > BRANCH_SPEED and (u_end[3 * i + 2] < 0.0) != loading[i]:
                loading[i] = not loading[i]
                switched = True
        if nonlinear and cap_in_solve(out, active, soil, laws, sliding, slide):
            switched = True  # a foot went onto the cone: solve again with it there
        if not nonlinear:
            if not switched:
                break
        elif it > 0 and not switched and forces_converged(out, f_last):
            break
        else:
            for r in range(12):
                f_last[r] = out[r // 3, r % 3]
    for i in range(4):
        if active[i]:
            fx, fy, fz = out[i, 0], out[i, 1], max(out[i, 2], 0.0)
            cap = laws[soil[i], 6] * fz
            n2 = fx * fx + fy * fy
            if n2 > cap * cap or sliding[i]:
                s = cap / n2**0.5 if n2 > 0.0 else 0.0
                fx, fy = fx * s, fy * s
                slipping[i] = True
            out[i, 0], out[i, 1], out[i, 2] = fx, fy, fz
        elif contact[i]:  # released in the soil: no normal force, so no shear (Coulomb), and its
            slipping[i] = True  # anchor follows it (a stale one left it released: measured 35 ms, 3 mm deep)
    update_anchors(out, slipping, anchors, kh, anchors_out)
    if mapped:
        to_world(out, frames, world, anchors_out, 3, 0)
    serial_generalized_force(x, nq, chain, qi, vi, R, out, tau)
    return released_count(contact, active)


@njit(cache=True)
def released_count(contact, active):
    """Feet in the soil that the implicit solve released (their force-free motion leaves it)."""
    n = 0
    for i in range(4):
        if contact[i] and not active[i]:
            n += 1
    return n


@njit(cache=True)
def solve_contact_forces(out, contact, F0, G, rhs, mob, act, h, implicit, u_end):
    """The feet's forces of one step into out[:, 0:3], from each contact row's law value F0, its
    derivative G = h dF/dp + dF/du and rhs = F0 - (dF/du) u (12 each): the implicit step solves
    (I - h G W) f = rhs + G u_free+ over the feet in contact, releasing feet whose normal force
    comes out negative and re-solving; the explicit one takes F0. Returns the feet still in
    contact (the friction cap is the caller's) and, implicit, fills u_end (12) with the feet's
    velocity at the end of the step, u_free+ + h W f. mob: SoilContactForce's flat mobility terms."""
    return solve_sliding_forces(out, contact, F0, G, rhs, mob, act, h, implicit, u_end, np.zeros(4, np.bool_),
                                np.zeros(12))


@njit(cache=True)
def solve_sliding_forces(out, contact, F0, G, rhs, mob, act, h, implicit, u_end, sliding, slide):
    """`solve_contact_forces` with the friction cap inside the solve for the feet `sliding` (4):
    their shear rows read f_t = slide[t] f_z (slide: mu times the slip's direction, per shear row
    of the 12), so that the capped force is the one the end-of-step velocities are solved with."""
    na = act.shape[0]
    oW, oB, o0 = 1, 1 + 144, 1 + 144 + 12 * na  # offsets of W, J M^-1 B and r0 in mob
    active = contact.copy()
    if implicit and contact.any():
        u_free = np.empty(12)
        for r in range(12):
            acc = mob[o0 + r]
            for c in range(na):
                acc += mob[oB + r * na + c] * act[c]
            u_free[r] = out[r // 3, 6 + r % 3] + h * acc
        while active.any():
            rows = np.empty(3 * int(active.sum()), np.int64)
            m = 0
            for i in range(4):
                if active[i]:
                    for k in range(3):
                        rows[m] = 3 * i + k
                        m += 1
            A = np.empty((m, m))
            bv = np.empty(m)
            for a in range(m):
                ra = rows[a]
                if sliding[ra // 3] and ra % 3 != 2:  # on the cone: f_t - slide f_z = 0
                    bv[a] = 0.0
                    for c in range(m):
                        A[a, c] = 1.0 if a == c else 0.0
                    A[a, a + 2 - ra % 3] = -slide[ra]
                    continue
                bv[a] = rhs[ra] + G[ra] * u_free[ra]
                for c in range(m):
                    A[a, c] = (1.0 if a == c else 0.0) - h * G[ra] * mob[oW + 12 * ra + rows[c]]
            f, ok = _solve(A, bv)
            if not ok:  # singular (cannot happen for W >= 0 and g < 0): the explicit law
                for a in range(m):
                    f[a] = F0[rows[a]]
            released = False
            for a in range(0, m, 3):
                if f[a + 2] < 0.0:
                    active[rows[a] // 3] = False
                    released = True
            if not released:
                for a in range(m):
                    out[rows[a] // 3, rows[a] % 3] = f[a]
                for r in range(12):
                    acc = 0.0
                    for c in range(m):
                        acc += mob[oW + 12 * r + rows[c]] * f[c]
                    u_end[r] = u_free[r] + h * acc
                break
    else:
        for i in range(4):
            if contact[i]:
                out[i, 0], out[i, 1], out[i, 2] = F0[3 * i], F0[3 * i + 1], F0[3 * i + 2]
    return active


@njit(cache=True)
def update_anchors(out, slipping, anchors, K_H, new):
    """The anchors after a step into `new` (12: [a_x, a_y, slip] per foot): an airborne foot's
    follows it, a slipping foot's moves so that the spring alone gives the capped force (slip
    accumulates). K_H: each foot's horizontal stiffness (4, N/m)."""
    for j in range(12):
        new[j] = anchors[j]
    for i in range(4):
        if out[i, 5] >= 0.0 or K_H[i] < 0.0:  # in the air, or on another family's soil
            new[3 * i], new[3 * i + 1] = out[i, 3], out[i, 4]
        elif slipping[i]:
            nx, ny = out[i, 3] + out[i, 0] / K_H[i], out[i, 4] + out[i, 1] / K_H[i]
            dx, dy = nx - anchors[3 * i], ny - anchors[3 * i + 1]
            new[3 * i + 2] = anchors[3 * i + 2] + (dx * dx + dy * dy) ** 0.5
            new[3 * i], new[3 * i + 1] = nx, ny


@njit(cache=True)
def contact_set_changed(depth, mob):
    """Whether a foot entered or left the soil since the mobility terms `mob` were computed:
    its penetration now (depth[i, 0] > 0: in the soil, along the normal) against the flags those
    terms stored (mob's last four entries, 1: in the soil)."""
    n = mob.shape[0]
    for i in range(4):
        if (depth[i, 0] > 0.0) != (mob[n - 4 + i] > 0.5):
            return True
    return False


@njit(cache=True)
def soil_update(x, nq, nv, act, anchors, entry, stored, refresh_now, chain, qi, vi, laws, rects, grid, meta, h, tree,
                out, slipping, tau, anchors_out, entry_out, depth, fresh):
    """One implicit step on the stored mobility terms `stored` (SoilContactForce's `_SolveStep`, in
    one call): soil_step on them; where the solve released a foot in the soil or a foot entered or
    left it since they were computed, fresh terms at x into `fresh` ([the feet_mobility_terms
    layout, the feet in the soil]) and the step solved again on them; on `refresh_now`, fresh
    terms only. tree: feet_mobility_terms' arrays after nv (FeetMobility.arrays). Returns
    whether `fresh` was written."""
    released = soil_step(x, nq, act, anchors, entry, chain, qi, vi, laws, rects, grid, meta, h, True, stored, out,
                         slipping, tau, anchors_out, entry_out, depth)
    changed = released > 0 or contact_set_changed(depth, stored)
    if not (changed or refresh_now):
        return False
    n = fresh.shape[0]
    feet_mobility_terms(x, nq, nv, tree[0], tree[1], tree[2], tree[3], tree[4], tree[5], tree[6], tree[7], tree[8],
                        fresh[:n - 4])
    for i in range(4):  # the feet in the soil at x: soil_step's depth there (SoilContactForce._InSoil)
        fresh[n - 4 + i] = 1.0 if depth[i, 0] > 0.0 else 0.0
    if changed:
        soil_step(x, nq, act, anchors, entry, chain, qi, vi, laws, rects, grid, meta, h, True, fresh, out, slipping,
                  tau, anchors_out, entry_out, depth)
    return True


FlushStaleCallers(soil_step, soil_update, sources=[ground_frames.__file__, floating_tree.__file__,
                                                  floating_tree.leg_dynamics.__file__])  # their cache holds
# serial_leg's, ground_frames', floating_tree's and leg_dynamics' kernels compiled in (see there)
