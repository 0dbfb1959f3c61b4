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
from locosoil.systems.soil.soil_kernel import BRANCH_SPEED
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
    for _ in range(3):  # the damper's branch where the step ends (soil_kernel.soil_step says why)
        # Per foot in contact: the explicit law F0, G = h dF/dp + dF/du and dF/du (diagonal), and
        # the right side's F0 - G_u u, all flat over (foot, axis).
        F0, G, rhs = [], [], []
        for i in contact:
            p, u = P[i], U[i]
            d, d_dot = -p[2], -u[2]
            k, b = normal_force_derivatives(law, d, d_dot, loading[i])
            fx = -KH * (p[0] - anchors[3 * i]) - BH * u[0]
            fy = -KH * (p[1] - anchors[3 * i + 1]) - BH * u[1]
            fz = normal_force(law, d, d_dot, loading[i])
            F0 += (fx, fy, fz)
            G += (gh, gh, -h * k - b)
            rhs += (fx + BH * u[0], fy + BH * u[1], fz + b * u[2])  # F0 - G_u u (G_u = -B)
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
            b_vec = np.array([rhs[3 * j + k] + G[3 * j + k] * u_free[3 * i + k]
                              for j, i in zip(idx, active) for k in range(3)], dtype=dtype)
            rows = [3 * i + k for i in active for k in range(3)]
            W = W_all if len(active) == n else W_all[np.ix_(rows, rows)]
            A = np.eye(len(g)) - h * np.array(g, dtype=dtype)[:, None] * W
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
                break
            active = [i for i in active if i not in released]
        # The feet's end-of-step vertical velocity, u_free+ + h W f: a branch it contradicts flips.
        flat = [v for i in active for v in force[i]]
        rows = [3 * i + k for i in active for k in range(3)]
        switched = False
        for i in active:
            uz = u_free[3 * i + 2] + h * sum(W_all[3 * i + 2, r] * fv for r, fv in zip(rows, flat))
            if abs(value_of(uz)) > BRANCH_SPEED and (value_of(uz) < 0.0) != loading[i]:
                loading[i] = not loading[i]
                switched = True
        if not switched:
            break
    for i in active:
        fx, fy, fz = force[i]
        fz = max(fz, 0.0)
        fx, fy, slip = cap_friction(mu * fz, fx, fy)
        force[i] = [fx, fy, fz]
        slipping[i] = slip
    for i in contact:  # released in the soil: no force, its anchor follows it (soil_kernel.soil_step)
        if i not in active:
            slipping[i] = True
    return force, slipping
