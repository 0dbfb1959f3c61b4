"""The soil estimator's per-sample step on plain arrays, compiled by numba when it is installed
(the `fast` extra; plain Python otherwise, the same results): SoilEstimator calls it once per
plant step with the observer's right-hand side, and it runs the rest of the sample in place on
the estimator's state (views of its Context's discrete state):
- the feet's forces, points and velocities (`foot_force_observer.leg_forces`);
- per foot, below the ground the robot sees (`grid`, `meta`: systems.soil.ground_frames' height
  map, or NoMap: flat at z = 0), the sinkage along the surface normal d = (h(x, y) - z) n_z and
  its rate d_dot = -n . v_WF, the force's normal part f_n = n . f and tangential |f_t|, and the
  tangential speed |v_WF + d_dot n|;
- a foot in stance, pressing (f_n > min_force), below the ground and not sliding, is a sample of
  the normal law: the change detector (`soil_regression.foot_reset`), the forces' scale and the
  bank's step (`soil_regression.foot_update`); every foot's sample goes to its traction
  (`traction_fit.foot_traction`), with whether the foot is in the ground (d > 0).
"""

import math

import numpy as np

# Called by their own names (see systems/soil/soil_kernel.py: a dispatcher bound to another name is slower).
from locosoil.systems.estimation import foot_force_observer, soil_regression, traction_fit
from locosoil.systems.estimation.foot_force_observer import leg_forces
from locosoil.systems.estimation.soil_regression import foot_estimate, foot_reset, foot_update
from locosoil.systems.estimation.traction_fit import foot_traction, foot_traction_estimate
from locosoil.systems.multibody import leg_dynamics
from locosoil.systems.multibody.leg_dynamics import leg_residual
from locosoil.systems.multibody.serial_leg import FlushStaleCallers
from locosoil.systems.soil import ground_frames
from locosoil.systems.soil.ground_frames import ground_point

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


@njit(cache=True)
def estimator_step(x, nq, chain, qi, vi, rhs, stance, grid, meta, normal_prm, traction_prm, loads,
                   theta, R, z, J, N, Y, misses, friction, samples):
    """One sample (see the module docstring). x: the state at the period's end; rhs: the
    observer's residual (FootForceObserver.residual, nv); stance (F: 1 in stance); normal_prm:
    soil_regression.regression_array; traction_prm: traction_fit.traction_array; loads: (the
    friction's least load, the usable traction's least load) (N). In place: the banks (theta, R,
    z, J, N), the forces' scale Y, the change detector's misses, the traction's rows `friction`
    (F x len(traction_fit.FIELDS)) and `samples` (F x 9: leg_forces' [f, p_WF, v_WF])."""
    leg_forces(x, nq, chain, qi, vi, rhs, samples)
    lam_j, min_force, slip_speed = normal_prm[1], normal_prm[3], traction_prm[0]
    for i in range(samples.shape[0]):
        fx, fy, fz = samples[i, 0], samples[i, 1], samples[i, 2]
        px, py, pz = samples[i, 3], samples[i, 4], samples[i, 5]
        vx, vy, vz = samples[i, 6], samples[i, 7], samples[i, 8]
        h, nx, ny, nz = ground_point(grid, meta, px, py)
        d = (h - pz) * nz
        d_dot = -(nx * vx + ny * vy + nz * vz)
        f_n = nx * fx + ny * fy + nz * fz
        f_t = math.sqrt((fx - f_n * nx) ** 2 + (fy - f_n * ny) ** 2 + (fz - f_n * nz) ** 2)
        v_t = math.sqrt((vx + d_dot * nx) ** 2 + (vy + d_dot * ny) ** 2 + (vz + d_dot * nz) ** 2)
        in_stance = stance[i] > 0.5
        # A sliding foot is left out of the normal law: the soil's step caps its shear after its
        # implicit solve, so its normal force is not the law's at the step's end.
        active = in_stance and f_n > min_force and d > 0.0 and v_t <= slip_speed
        if active:
            foot_reset(theta, R, z, J, N, misses, i, d, d_dot, f_n, normal_prm)
        if N[i] <= 0.0:  # a reset bank: its forces' scale afresh
            Y[i] = 0.0
        if active:
            Y[i] = lam_j * Y[i] + f_n * f_n
            foot_update(theta, R, z, J, N, i, d, d_dot, f_n, normal_prm)
        foot_traction(friction[i], in_stance, f_n > loads[0], f_n > loads[1], f_n, f_t, v_t, px, py, traction_prm,
                      d > 0.0)



@njit(cache=True)
def estimator_sample(xd, at, x, u, half_feedback, h, nq, chain, qi, vi, inertia, joint_terms, gravity, B_legs,
                     stance, grid, meta, normal_prm, traction_prm, loads, n_candidates, samples):
    """SoilEstimator's whole sample in one call, in place on its state vector xd (the Context's
    discrete state): the actuation u's state feedback moved to the period's mean state (u +=
    half_feedback (x_prev - x); half_feedback 0 x 0: none), the observer's residual
    (leg_dynamics.leg_residual), `estimator_step`, the forces and x_prev written back. at: the
    offsets in xd of [x_prev, theta, R, z, J, N, Y, misses, friction, forces, friction's fields]."""
    nx, F, C = len(x), stance.shape[0], n_candidates
    x_prev = xd[at[0]:at[0] + nx].copy()
    if half_feedback.shape[0] > 0:
        for r in range(len(u)):
            acc = 0.0
            for c in range(nx):
                acc += half_feedback[r, c] * (x_prev[c] - x[c])
            u[r] += acc
    rhs = np.empty(nx - nq)
    leg_residual(x_prev, x, u, h, nq, chain, qi, vi, inertia, joint_terms, gravity, B_legs, rhs)
    estimator_step(x, nq, chain, qi, vi, rhs, stance, grid, meta, normal_prm, traction_prm, loads,
                   xd[at[1]:at[1] + F * C * 2].reshape((F, C, 2)), xd[at[2]:at[2] + F * C * 4].reshape((F, C, 2, 2)),
                   xd[at[3]:at[3] + F * C * 2].reshape((F, C, 2)), xd[at[4]:at[4] + F * C].reshape((F, C)),
                   xd[at[5]:at[5] + F], xd[at[6]:at[6] + F], xd[at[7]:at[7] + F],
                   xd[at[8]:at[8] + F * at[10]].reshape((F, at[10])), samples)
    for i in range(F):
        for k in range(3):
            xd[at[9] + 3 * i + k] = samples[i, k]
    xd[at[0]:at[0] + nx] = x


@njit(cache=True)
def pack_estimate(xd, at, start, normal_prm, traction_prm, n_candidates, cols):
    """The `soil_estimate` output from the state xd into xd[start:start + F cols[15]]
    (systems.soil.soil_estimate's layout, cols[15] values a foot): per foot its normal law
    (`soil_regression.foot_estimate`, ESTIMATE_KEYS' eight values at cols[0:8]), its traction
    (`traction_fit.foot_traction_estimate`'s six at cols[8:14], its bounds' flags 1 / 0 already) and
    its sample count at cols[14]; the other fields 0; a nan as 0 and an infinity as 1e9 (negative:
    the largest float's negative: numpy's nan_to_num(posinf=1e9)). at: estimator_sample's offsets."""
    F, C, width = at[6] - at[5], n_candidates, cols[15]  # the feet: N's length (Y follows it)
    theta = xd[at[1]:at[1] + F * C * 2].reshape((F, C, 2))
    R = xd[at[2]:at[2] + F * C * 4].reshape((F, C, 2, 2))
    J, N, Y = xd[at[4]:at[4] + F * C].reshape((F, C)), xd[at[5]:at[5] + F], xd[at[6]:at[6] + F]
    friction = xd[at[8]:at[8] + F * at[10]].reshape((F, at[10]))
    law, traction = np.empty(8), np.empty(6)
    for f in range(F):
        out = xd[start + f * width:start + (f + 1) * width]
        out[:] = 0.0
        foot_estimate(theta, R, J, N, Y, f, normal_prm, law)
        foot_traction_estimate(friction[f], traction_prm, traction)
        for k in range(8):
            out[cols[k]] = law[k]
        for k in range(6):
            out[cols[8 + k]] = traction[k]
        out[cols[14]] = N[f]
        for k in range(width):
            v = out[k]
            if v != v:
                out[k] = 0.0
            elif v == np.inf:
                out[k] = 1e9
            elif v == -np.inf:
                out[k] = -1.7976931348623157e308


# its cache holds the compiled functions it calls from these files (and serial_leg's)
FlushStaleCallers(estimator_step, estimator_sample, pack_estimate, sources=[
    foot_force_observer.__file__, soil_regression.__file__, traction_fit.__file__, ground_frames.__file__,
    leg_dynamics.__file__])
