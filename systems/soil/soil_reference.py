"""The implicit soil step in plain Python (lists of float or AutoDiffXd): the reference that the
compiled kernel (`soil_kernel`) is tested against, and what the AutoDiffXd SoilContactForce runs
when Drake linearizes the station. Also the feet's Jacobian and mobility terms of the implicit
scheme (W = J M^-1 J^T, J M^-1 B, J M^-1 (tau_g - C v)) from a plant and its context.
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from scipy.linalg.lapack import dgesv, dposv

from locosoil.systems.multibody.autodiff_linalg import solve_generic, value_of
from locosoil.systems.soil.soil_kernel import BRANCH_SPEED, NEWTON_PASSES, NEWTON_TOL
from locosoil.systems.soil.soil_law import cap_friction, normal_force, normal_force_derivatives


class SoilSolution:
    """Per-step result shared by the outputs and the update (a cache entry's value), per foot:
    force (N, world), p_WF (m), v_WF (m/s), slipping; and tau, the generalized force (nv). The
    reference path fills Python lists of scalars (float or AutoDiffXd); the kernel path numpy
    arrays (`out` 4 x 9, whose column blocks force, p and u are views)."""

    def __init__(self, n_feet: int, nv: int = 0, kernel: bool = False):
        self.kernel = kernel
        if kernel:
            self.out = np.zeros((n_feet, 9))
            self.force, self.p, self.u = self.out[:, 0:3], self.out[:, 3:6], self.out[:, 6:9]
            self.slipping = np.zeros(n_feet, np.bool_)
            self.tau = np.zeros(nv)
            self.depth = np.zeros((n_feet, 2))  # d (m) along the ground's normal, its rate (m/s)
            # the step's state after it: the anchors, each foot's entered soil, fresh mobility terms or None
            self.anchors_out, self.entry_out, self.fresh = np.zeros(3 * n_feet), np.zeros(n_feet), None
        else:
            self.force = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
            self.p = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
            self.u = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
            self.slipping = [False] * n_feet
            self.tau = None

    def __deepcopy__(self, memo):  # value type for AbstractValue (pydrake deep-copies)
        c = SoilSolution(len(self.slipping), 0 if self.tau is None else len(self.tau), self.kernel)
        if self.kernel:
            c.out[:] = self.out
            c.slipping[:] = self.slipping
            c.tau[:] = self.tau
            c.depth[:] = self.depth
            c.anchors_out[:], c.entry_out[:] = self.anchors_out, self.entry_out
            c.fresh = None if self.fresh is None else self.fresh.copy()
        else:
            c.force = [list(f) for f in self.force]
            c.p = [list(f) for f in self.p]
            c.u = [list(f) for f in self.u]
            c.slipping = list(self.slipping)
            c.tau = None if self.tau is None else np.array(self.tau)
        return c


def feet_jacobian(plant, ctx, feet, floating: bool = True) -> np.ndarray:
    """J (3 n x nv): the feet points' translational Jacobians w.r.t. v, world frame (float, or
    AutoDiffXd with floating=False and an AutoDiffXd plant); `feet`: Frames (their origins) or
    (Frame, point in it) pairs."""
    world = plant.world_frame()
    p0 = np.zeros(3) if floating else np.array([AutoDiffXd(0.0)] * 3, dtype=object)
    rows = []
    for f in feet:  # a Frame (its origin) or (Frame, the point in it)
        frame, p = f if isinstance(f, tuple) else (f, p0)
        rows.append(plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, p, world, world))
    return np.vstack(rows)


def foot_effective_masses(plant, ctx, feet) -> np.ndarray:
    """Effective masses (kg), 4 x 3: 1 / W_kk of each foot (LEG_NAMES order) along world x, y, z,
    at the context's configuration. The explicit step bound uses the smallest."""
    J = feet_jacobian(plant, ctx, feet)
    W = J @ np.linalg.solve(plant.CalcMassMatrix(ctx), J.T)
    return (1.0 / np.diag(W)).reshape(-1, 3)


def feet_mobility(plant, ctx, feet, B, x, floating: bool = True) -> np.ndarray:
    """[1, W, J M^-1 B, J M^-1 (tau_g - C v)] flattened (row-major), at plant state x; `ctx` is a
    scratch context of `plant`, overwritten. Float: one Cholesky solve (M is SPD)."""
    plant.SetPositionsAndVelocities(ctx, x)
    J = feet_jacobian(plant, ctx, feet, floating)
    M = plant.CalcMassMatrix(ctx)
    r0 = plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx)
    m, na = J.shape[0], B.shape[1]
    rhs = np.empty((len(r0), m + na + 1), dtype=float if floating else object)
    rhs[:, :m], rhs[:, m:m + na], rhs[:, -1] = J.T, B, r0
    if floating:
        _, sol, info = dposv(M, rhs)
        if info != 0:  # not positive definite (it always is): the general solver
            sol = np.linalg.solve(M, rhs)
        JS = J @ sol
        out = np.empty(1 + m * m + m * na + m)
        out[0] = 1.0
    else:
        JS = J.dot(solve_generic(M, rhs))
        out = np.empty(1 + m * m + m * na + m, dtype=object)
        out[0] = AutoDiffXd(1.0)
    out[1:1 + m * m] = JS[:, :m].ravel()
    out[1 + m * m:1 + m * m + m * na] = JS[:, m:m + na].ravel()
    out[1 + m * m + m * na:] = JS[:, -1]
    return out


def reference_forces(law, h: float, implicit: bool, P, U, anchors, mobility, actuation, floating: bool = True):
    """(force, slipping) per foot: the soil's force (N, world, lists) at foot positions P and
    velocities U (lists of [x, y, z]) with anchors [a_x, a_y, slip] per foot; `mobility()` and
    `actuation()` give (W, J M^-1 B, J M^-1 (tau_g - C v)) and u, called only when the implicit
    step needs them. SoilContactForce's module docstring states the scheme."""
    n = len(P)
    force = [[0.0, 0.0, 0.0] for _ in range(n)]
    slipping = [False] * n
    contact = [i for i in range(n) if P[i][2] < 0.0]
    if not contact:
        return force, slipping
    dtype = float if floating else object
    KH, BH, mu = law.K_H, law.B_H, law.mu
    gh = -h * KH - BH
    loading = {i: value_of(U[i][2]) < 0.0 for i in contact}  # the start's branch (the damper acts going in)
    if implicit:
        W_all, JMinvB, r0 = mobility()
        # The feet's velocity at the end of the step without soil forces, flat over feet.
        u_free = (np.array(U, dtype=dtype).ravel() + h * (JMinvB.dot(actuation()) + r0)).tolist()
    # Eq. 4 (not linear in d): Newton passes on f = F(p+, u+) with the friction cap inside the
    # solve (soil_kernel.soil_step, newton_row, cap_in_solve).
    nonlinear = law.nonlinear or law.n != 1.0
    u_end = [0.0] * (3 * n)
    sliding, slide = [False] * n, [0.0] * (3 * n)
    f_last = [0.0] * (3 * n)
    for it in range(3 + (NEWTON_PASSES if nonlinear else 0)):
        # Per foot in contact: the law's value F0, G = h dF/dp + dF/du and the right side, all
        # flat over (foot, axis): at the step's start (p, u) F0 - G_u u (G_u = -B); where the
        # last pass ended (p + h u_e, u_e), F_e - G u_e.
        F0, G, rhs = [], [], []
        for i in contact:
            p, u = P[i], U[i]
            if it == 0 or not nonlinear:
                d, d_dot, e = -p[2], -u[2], [0.0, 0.0, 0.0]
            else:
                e = u_end[3 * i:3 * i + 3]
                d, d_dot = -(p[2] + h * e[2]), -e[2]
            inside = value_of(d) > 0.0
            k, b = normal_force_derivatives(law, d, d_dot, loading[i]) if inside else (0.0, 0.0)
            fz = normal_force(law, d, d_dot, loading[i]) if inside else 0.0
            fx = -KH * (p[0] + h * e[0] - anchors[3 * i]) - BH * (u[0] if it == 0 or not nonlinear else e[0])
            fy = -KH * (p[1] + h * e[1] - anchors[3 * i + 1]) - BH * (u[1] if it == 0 or not nonlinear else e[1])
            gz = -h * k - b
            F0 += (fx, fy, fz)
            G += (gh, gh, gz)
            if it == 0 or not nonlinear:
                rhs += (fx + BH * u[0], fy + BH * u[1], fz + b * u[2])
            else:
                rhs += (fx - gh * e[0], fy - gh * e[1], fz - gz * e[2])
        force = [[0.0, 0.0, 0.0] for _ in range(n)]
        if not implicit:
            active = contact
            for j, i in enumerate(contact):
                force[i] = F0[3 * j:3 * j + 3]
            break
        active = list(contact)
        while active:
            idx = [contact.index(i) for i in active]
            g = [G[3 * j + k] for j in idx for k in range(3)]
            b_vec = [rhs[3 * j + k] + G[3 * j + k] * u_free[3 * i + k] for j, i in zip(idx, active) for k in range(3)]
            rows = [3 * i + k for i in active for k in range(3)]
            W = W_all if len(active) == n else W_all[np.ix_(rows, rows)]
            A = np.eye(len(g), dtype=dtype) - h * np.array(g, dtype=dtype)[:, None] * W
            for a, r in enumerate(rows):
                if sliding[r // 3] and r % 3 != 2:  # on the cone: f_t - slide f_z = 0
                    A[a, :] = 0.0
                    A[a, a] = 1.0
                    A[a, a + 2 - r % 3] = -slide[r]
                    b_vec[a] = 0.0
            b_vec = np.array(b_vec, dtype=dtype)
            if floating:
                lu, piv, f, info = dgesv(A, b_vec)  # LAPACK directly: ~3 us less than np.linalg
                if info != 0:  # singular (cannot happen for W >= 0 and g < 0): the explicit law
                    f = np.array([F0[3 * j + k] for j in idx for k in range(3)])
            else:
                f = solve_generic(A, b_vec)
            f = f.tolist()
            released = [i for j, i in enumerate(active) if f[3 * j + 2] < 0.0]
            if not released:
                for j, i in enumerate(active):
                    force[i] = f[3 * j:3 * j + 3]
                # The feet's end-of-step velocity, u_free+ + h W f.
                u_end = [u_free[r] + h * sum(W_all[r, c] * fv for c, fv in zip(rows, f)) for r in range(3 * n)]
                break
            active = [i for i in active if i not in released]
        switched = False  # a branch the end-of-step vertical velocity contradicts flips
        for i in active:
            uz = u_end[3 * i + 2]
            if abs(value_of(uz)) > BRANCH_SPEED and (value_of(uz) < 0.0) != loading[i]:
                loading[i] = not loading[i]
                switched = True
        if nonlinear and _cap_in_solve(force, active, mu, sliding, slide):
            switched = True
        if not nonlinear:
            if not switched:
                break
        elif it > 0 and not switched and _converged(force, f_last):
            break
        else:
            f_last = [force[r // 3][r % 3] for r in range(3 * n)]
    for i in active:
        fx, fy, fz = force[i]
        fz = max(fz, 0.0)
        fx, fy, slip = cap_friction(mu * fz, fx, fy, always=sliding[i])
        force[i] = [fx, fy, fz]
        slipping[i] = slip
    for i in contact:  # released in the soil: no force, its anchor follows it (soil_kernel.soil_step)
        if i not in active:
            slipping[i] = True
    return force, slipping


def _cap_in_solve(force, active, mu, sliding, slide) -> bool:
    """soil_kernel.cap_in_solve on the reference's lists: feet beyond their cone slide from the
    next pass on, along this pass's shear; whether one was added."""
    added = False
    for i in active:
        if sliding[i]:
            continue
        fx, fy, fz = force[i]
        cap = mu * max(value_of(fz), 0.0)
        n2 = value_of(fx) ** 2 + value_of(fy) ** 2
        if n2 > cap * cap and n2 > 0.0:
            norm = (fx * fx + fy * fy) ** 0.5
            sliding[i] = True
            slide[3 * i], slide[3 * i + 1] = mu * fx / norm, mu * fy / norm
            added = True
    return added


def _converged(force, f_last) -> bool:
    """soil_kernel.forces_converged on the reference's lists (force per foot, f_last flat)."""
    flat = [value_of(v) for f in force for v in f]
    return all(abs(f - value_of(g)) <= NEWTON_TOL * (1.0 + abs(f)) for f, g in zip(flat, f_last))
