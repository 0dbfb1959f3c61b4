"""The Bekker soil's per-step kernel: the feet's kinematics, the Bekker-Wong / Janosi-Hanamoto
law with plastic footprints (`bekker_law`, whose plain-Python functions it must match) and the
implicit step shared with the spring-damper (`soil_kernel.solve_contact_forces`); numba-compiled
when the `fast` extra is installed, plain Python otherwise.

Layout of the arguments (LEG_NAMES order, 4 feet), beside soil_kernel's x, act, chain, qi, vi, mob:
- laws: one row per soil, BekkerLaw.as_vector(), [k, n, K_e, R, c, tan_phi, K_shear, radius, area]:
  row 0 the scenario's terrain, row k the ground's k-th patch (soil_kernel's `laws`, with `rects`,
  `grid` and `meta`: on a height map each pad's law is evaluated in its contact frame, sinkage
  along the surface normal, shear in the tangent plane, `systems.soil.ground_frames`); a row of
  -1 (ground_frames.ABSENT) is a region of the spring-damper's family: a pad there is free;
- feet: per foot [footprint (index into the list, -1: above the surface), touching (0/1: the pad
  presses the footprint's floor), a_x, a_y (m, where it touched: the shear's origin), slip (m)]
  (4 x 5, flat);
- prints: [created (count of footprints ever made), then per footprint x, y (m, its centre),
  z_p (m, plastic depth), sigma_peak (Pa), t_made (s)] (1 + 5 N, flat): a ring of N footprints,
  the oldest overwritten when full; t: the step's time (s);
- entry, entry_out: per foot the law row of the soil it entered, before and after the step (-1:
  out of the soil; soil_kernel's, `ground_frames.keep_entry_soil`).
A pad that goes below the undisturbed surface (z > 0) takes the nearest footprint whose centre
(world x, y) lies within one radius of it (it steps back into its print), or makes a new one on
virgin soil; the footprint's depths are along the normal.
Outputs: `out` (4 x 9: force, p_WF, v_WF), `slipping`, `tau` (J^T f), `feet_out`, `prints_out`,
`entry_out`, `depth` (4 x 2: z along the normal and its rate).
"""

import math

import numpy as np

from locosoil.systems.soil.bekker_law import J_SLIP_FACTOR  # |j| / K beyond which the anchor follows the pad
from locosoil.systems.multibody.serial_leg import FlushStaleCallers, serial_foot_kinematics, serial_generalized_force
from locosoil.systems.soil import ground_frames, soil_kernel
from locosoil.systems.soil.ground_frames import FRAME_FIELDS, enter_frames, to_world
from locosoil.systems.soil.soil_kernel import (njit, released_count,
                                         solve_contact_forces)

FOOT_FIELDS = 5  # per foot in `feet`
PRINT_FIELDS = 5  # per footprint in `prints`


@njit(cache=True)
def janosi_factor(j, K):
    """(1 - exp(-j / K)) / j, 1 / K at j = 0 (bekker_law.janosi_factor)."""
    x = j / K
    if x < 1e-6:
        return (1.0 - 0.5 * x) / K
    return -math.expm1(-x) / j


@njit(cache=True)
def pad_pressure(law, z, z_p):
    """(sigma (Pa), d sigma / dz (Pa/m), virgin: the yield curve governs) for z > z_p."""
    k, n, K_e = law[0], law[1], law[2]
    sv = k * z**n
    se = K_e * (z - z_p)
    if sv <= se:
        return sv, n * k * max(z, 1e-6) ** (n - 1.0), True
    return se, K_e, False


@njit(cache=True)
def find_footprint(prints, px, py, radius):
    """The index of the nearest footprint whose centre is within `radius` of (px, py), or -1."""
    n_made = int(prints[0])
    cap = (prints.shape[0] - 1) // PRINT_FIELDS
    best, best_d2 = -1, radius * radius
    for j in range(min(n_made, cap)):
        o = 1 + PRINT_FIELDS * j
        dx, dy = prints[o] - px, prints[o + 1] - py
        d2 = dx * dx + dy * dy
        if d2 < best_d2:
            best, best_d2 = j, d2
    return best


@njit(cache=True)
def bekker_step(x, nq, act, feet, prints, entry, chain, qi, vi, laws, rects, grid, meta, h, implicit, mob, out,
                slipping, tau, feet_out, prints_out, entry_out, t, depth):
    """One step of the Bekker soil at state x (see the module docstring); fills the outputs and
    returns how many feet in the soil the implicit solve released."""
    R = serial_foot_kinematics(x, nq, chain, qi, vi, out)
    soil = np.zeros(4, np.int64)
    mapped = meta[0] != 0.0  # each pad in its contact frame (ground_frames); the law below is the flat one
    frames = np.empty((4 if mapped else 0, FRAME_FIELDS))
    world = np.empty((4, 6))
    feet, mob = enter_frames(out, feet, FOOT_FIELDS, 2, rects, chain, grid, meta, implicit, mob, act, entry,
                             entry_out, soil, frames, world, depth)
    cap_n = (prints.shape[0] - 1) // PRINT_FIELDS
    prints_out[:] = prints
    feet_out[:] = feet
    F0 = np.zeros(12)
    G = np.zeros(12)
    rhs = np.zeros(12)
    contact = np.zeros(4, np.bool_)
    zs = np.zeros(4)
    for i in range(4):
        o = FOOT_FIELDS * i
        law = laws[soil[i]]
        c, tan_phi, K_j, radius, A = law[4], law[5], law[6], law[7], law[8]
        Rd = law[3]
        b = A * Rd  # N s/m, the pad's damping (normal and horizontal)
        out[i, 0] = out[i, 1] = out[i, 2] = 0.0
        slipping[i] = False
        px, py, pz, ux, uy, uz = out[i, 3], out[i, 4], out[i, 5], out[i, 6], out[i, 7], out[i, 8]
        z = -pz
        zs[i] = z
        if z <= 0.0 or law[0] < 0.0:  # above the surface (or on another family's soil): free, ready to touch down
            feet_out[o], feet_out[o + 1], feet_out[o + 2], feet_out[o + 3] = -1.0, 0.0, px, py
            continue
        j = int(feet_out[o])
        if j < 0:  # entering the soil: its own old footprint, or virgin soil (centres in world x, y)
            j = find_footprint(prints_out, world[i, 0], world[i, 1], radius)
            if j < 0:
                j = int(prints_out[0]) % cap_n
                q = 1 + PRINT_FIELDS * j
                prints_out[q], prints_out[q + 1], prints_out[q + 2], prints_out[q + 3] = world[i, 0], world[i, 1], 0.0, 0.0
                prints_out[q + 4] = t
                prints_out[0] += 1.0
            feet_out[o] = float(j)
        z_p = prints_out[1 + PRINT_FIELDS * j + 2]
        if z <= z_p:  # inside its footprint, above the floor
            feet_out[o + 1], feet_out[o + 2], feet_out[o + 3] = 0.0, px, py
            continue
        if feet_out[o + 1] == 0.0:  # touches the floor: the shear's origin
            feet_out[o + 1], feet_out[o + 2], feet_out[o + 3] = 1.0, px, py
        contact[i] = True
        sigma, dsigma, _ = pad_pressure(law, z, z_p)
        fz = A * (sigma - Rd * uz)  # z_dot = -u_z
        jx, jy = px - feet_out[o + 2], py - feet_out[o + 3]
        T = A * c + max(fz, 0.0) * tan_phi
        s = T * janosi_factor(math.sqrt(jx * jx + jy * jy), K_j)
        fx, fy = -s * jx - b * ux, -s * jy - b * uy
        F0[3 * i], F0[3 * i + 1], F0[3 * i + 2] = fx, fy, fz
        gh = -h * s - b
        G[3 * i], G[3 * i + 1], G[3 * i + 2] = gh, gh, -h * A * dsigma - b
        rhs[3 * i], rhs[3 * i + 1], rhs[3 * i + 2] = fx + b * ux, fy + b * uy, fz + b * uz
    active = solve_contact_forces(out, contact, F0, G, rhs, mob, act, h, implicit, np.zeros(12))
    for i in range(4):
        if not contact[i]:
            continue
        o = FOOT_FIELDS * i
        law = laws[soil[i]]
        k, n, K_e, c, tan_phi, K_j, A = law[0], law[1], law[2], law[4], law[5], law[6], law[8]
        px, py = out[i, 3], out[i, 4]
        if active[i]:  # the traction limit
            fx, fy, fz = out[i, 0], out[i, 1], max(out[i, 2], 0.0)
            T = A * c + fz * tan_phi
            n2 = fx * fx + fy * fy
            if n2 > T * T:
                sc = T / math.sqrt(n2)
                fx, fy = fx * sc, fy * sc
                slipping[i] = True
            out[i, 0], out[i, 1], out[i, 2] = fx, fy, fz
        # The footprint yields where the virgin curve governs (from the step's start state).
        q = 1 + PRINT_FIELDS * int(feet_out[o])
        z = zs[i]
        sigma, _, _ = pad_pressure(law, z, prints_out[q + 2])
        prints_out[q + 2] = max(prints_out[q + 2], z - k * z**n / K_e)
        prints_out[q + 3] = max(prints_out[q + 3], sigma)
        # Shear failure: beyond J_SLIP_FACTOR K the anchor follows the pad.
        jx, jy = px - feet_out[o + 2], py - feet_out[o + 3]
        jn = math.sqrt(jx * jx + jy * jy)
        j_max = J_SLIP_FACTOR * K_j
        if jn > j_max:
            move = (jn - j_max) / jn
            feet_out[o + 2] += move * jx
            feet_out[o + 3] += move * jy
            feet_out[o + 4] += jn - j_max
            slipping[i] = True
    if mapped:
        to_world(out, frames, world, feet_out, FOOT_FIELDS, 2)
    serial_generalized_force(x, nq, chain, qi, vi, R, out, tau)
    return released_count(contact, active)


FlushStaleCallers(bekker_step, sources=[ground_frames.__file__, soil_kernel.__file__])  # its cache holds
# serial_leg's, ground_frames' and soil_kernel's (solve_contact_forces) kernels compiled in (see there)
