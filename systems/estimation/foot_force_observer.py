"""The feet's ground forces from the joint torques and the model: the rigid-body equations of the
legs' rows, with the acceleration differenced over one sample period.

Over one plant step [t - h, t] the soil's force on foot i, f_i (N, world), is held (the soil
system's step), and the leg joints' rows of
    M(q) v_dot + C(q, v) v = tau_g(q) - D v + B u + sum_i J_i^T f_i   (D: the joints' damping)
hold the three unknowns of each foot alone (a foot's force reaches no other leg's joints). With
v_dot = (v(t) - v(t - h)) / h and M, C v, tau_g at the step's midpoint, per leg
    J_i,leg^T f_i = [M v_dot + C v - tau_g + D v - B u]_leg,
a 3 x 3 solve; u is the actuation applied over the step (what the robot commands, or its joint
torque sensing). The right-hand side is one inverse-dynamics pass of the plant (O(n), no mass
matrix: `FootForceObserver.residual`); the feet's points, velocities and leg Jacobians come from
the legs' serial chains (systems/multibody/serial_leg, compiled) and the solves from
`leg_forces`, compiled. Exact but for the variation of M, C over 0.5 ms and of the state-feedback
part of u within the step; measured against the soil's own force in tests/test_soil_estimator.py.
The right-hand side's leg rows are those of one compiled Newton-Euler pass over the legs
(systems/multibody/leg_dynamics, ~7 us), the plant's own inverse dynamics (`drake_residual`,
~40 us from Python) its reference.
"""

import math

import numpy as np
from pydrake.multibody.tree import MultibodyForces

# Called by their own names (see systems/soil/soil_kernel.py: a dispatcher bound to another name is slower).
from locosoil.systems.multibody.leg_dynamics import LegInertias, leg_residual
from locosoil.systems.multibody.serial_leg import (FlushStaleCallers, RobotLegs, SerialChainArrays, leg_jacobian_body,
                                                   serial_foot_kinematics)

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


class FootForceObserver:
    """The plant's part of the observer.

    Args:
        plant: the robot model the estimator believes (the controllers' plant).
        legs: its legs (serial_leg.RobotLegs' form); None: the plant's point feet.
    """

    def __init__(self, plant, legs=None):
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()  # scratch of drake_residual, overwritten by every call
        self._forces = MultibodyForces(plant)
        self._B = plant.MakeActuationMatrix()
        self._nq = plant.num_positions()
        legs = legs or RobotLegs(plant)
        self._chain, self._qi, self._vi = SerialChainArrays(plant, legs)
        # what leg_residual takes (public: estimator_step.estimator_sample calls it compiled)
        self.inertia, self.joint_terms = LegInertias(plant, legs)
        self.gravity = np.array(plant.gravity_field().gravity_vector(), float)
        self.B_legs = np.ascontiguousarray(self._B[self._vi.ravel()])  # the legs' rows of B (12 x na)

    def _Midpoint(self, x_prev, x):
        mid = 0.5 * (x_prev + x)
        mid[0:4] *= 1.0 / math.sqrt(mid[0] * mid[0] + mid[1] * mid[1] + mid[2] * mid[2] + mid[3] * mid[3])
        return mid

    def residual(self, x_prev, x, u, h: float) -> np.ndarray:
        """M v_dot + C v - tau_g + D v - B u (nv) over the step from x_prev to x (h s) under actuation
        u, with M, C v and tau_g at the step's midpoint (its quaternion normalized), on the legs'
        rows (the observer's only ones; the other rows are 0)."""
        rhs = np.empty(len(x) - self._nq)
        leg_residual(x_prev, x, u, h, self._nq, self._chain, self._qi, self._vi, self.inertia, self.joint_terms,
                     self.gravity, self.B_legs, rhs)
        return rhs

    def drake_residual(self, x_prev, x, u, h: float) -> np.ndarray:
        """`residual` on every row from the plant's inverse dynamics (the reference)."""
        plant, ctx, nq = self._plant, self._ctx, self._nq
        plant.SetPositionsAndVelocities(ctx, self._Midpoint(x_prev, x))
        plant.CalcForceElementsContribution(ctx, self._forces)  # gravity, the joints' damping
        return plant.CalcInverseDynamics(ctx, (x[nq:] - x_prev[nq:]) / h, self._forces) - self._B @ u


@njit(cache=True)
def leg_forces(x, nq, chain, qi, vi, rhs, out):
    """Per leg i, at state x: f_i (N, world) solving (R_WB J_i)^T f_i = rhs[vi[i]] (J_i the leg's
    Jacobian in the trunk's frame at the foot's centre, at the step's end: 0.5 ms changes it
    little), the foot's lowest point p_WF (m: where the sinkage is measured) and its centre's
    velocity v_WF (m/s), into out[i] = [f (3), p (3), v (3)]."""
    R = serial_foot_kinematics(x, nq, chain, qi, vi, out)  # p and v into out[:, 3:9]
    J = np.empty((3, 3))
    A = np.empty((3, 3))
    for i in range(chain.shape[0]):
        leg_jacobian_body(x, chain, qi, i, J)
        for r in range(3):  # A = (R J)^T
            for c in range(3):
                A[r, c] = R[c, 0] * J[0, r] + R[c, 1] * J[1, r] + R[c, 2] * J[2, r]
        b0, b1, b2 = rhs[vi[i, 0]], rhs[vi[i, 1]], rhs[vi[i, 2]]
        # Cramer's rule on the 3 x 3 (a leg's Jacobian away from its singular stretch)
        c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
        c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
        c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
        det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
        if det == 0.0 or not math.isfinite(det):
            out[i, 0], out[i, 1], out[i, 2] = 0.0, 0.0, 0.0
            continue
        c10 = A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]
        c11 = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
        c12 = A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
        c20 = A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]
        c21 = A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]
        c22 = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        out[i, 0] = (c00 * b0 + c10 * b1 + c20 * b2) / det
        out[i, 1] = (c01 * b0 + c11 * b1 + c21 * b2) / det
        out[i, 2] = (c02 * b0 + c12 * b1 + c22 * b2) / det


FlushStaleCallers(leg_forces)  # its cache holds serial_leg's kinematics
