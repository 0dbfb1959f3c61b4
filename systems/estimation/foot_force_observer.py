"""The feet's ground forces from the joint torques and the model: the rigid-body equations of the
legs' rows, with the acceleration differenced over one sample period.

Over one plant step [t - h, t] the soil's force on foot i, f_i (N, world), is held (the soil
system's step), and the leg joints' rows of
    M(q) v_dot + C(q, v) v = tau_g(q) + B u + sum_i J_i^T f_i
hold the three unknowns of each foot alone (a foot's force reaches no other leg's joints). With
v_dot = (v(t) - v(t - h)) / h and M, C v, tau_g at the step's midpoint, per leg
    J_i,leg^T f_i = [M v_dot + C v - tau_g - B u]_leg,
a 3 x 3 solve; u is the actuation applied over the step (what the robot commands, or its joint
torque sensing). Exact but for the variation of M, C over 0.5 ms and of the state-feedback part
of u within the step; measured against the soil's own force in tests/test_soil_estimator.py.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable


@dataclasses.dataclass
class FootKinematics:
    """At the sample's end state: the foot points p_WF (4 x 3, m), their velocities v_WF (4 x 3,
    m/s) and the legs' Jacobian blocks (4 x 3 x 3)."""

    p: np.ndarray
    v: np.ndarray
    J_leg: np.ndarray


class FootForceObserver:
    """Evaluates foot forces on a scratch context of `plant` (overwritten by every call).

    Args:
        plant: the robot model the estimator believes (the controllers' plant).
        feet: the foot frames' names, LEG_NAMES order.
        leg_v: (4, 3) the legs' joints' velocity indices.
    """

    def __init__(self, plant, feet, leg_v):
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._frames = [plant.GetFrameByName(name) for name in feet]
        self._world = plant.world_frame()
        self._leg_v = np.asarray(leg_v, int)
        self._B = plant.MakeActuationMatrix()
        self._nq = plant.num_positions()

    def kinematics(self, x) -> FootKinematics:
        """The feet at state x (sets the scratch context to x)."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        v = x[self._nq:]
        p = np.zeros((len(self._frames), 3))
        vf = np.zeros_like(p)
        J_leg = np.zeros((len(self._frames), 3, 3))
        for i, frame in enumerate(self._frames):
            p[i] = plant.CalcPointsPositions(ctx, frame, np.zeros(3), self._world)[:, 0]
            J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                        self._world, self._world)
            vf[i] = J @ v
            J_leg[i] = J[:, self._leg_v[i]]
        return FootKinematics(p, vf, J_leg)

    def forces(self, x_prev, x, u, h: float, J_leg) -> np.ndarray:
        """f_i (4 x 3, N, world) held over the step from x_prev to x (h s) under actuation u, with
        the legs' Jacobian blocks J_leg (4 x 3 x 3, at the step's end: 0.5 ms changes them little)."""
        plant, ctx, nq = self._plant, self._ctx, self._nq
        mid = 0.5 * (x_prev + x)
        quat = mid[0:4]
        mid[0:4] = quat / np.linalg.norm(quat)
        plant.SetPositionsAndVelocities(ctx, mid)
        M = plant.CalcMassMatrix(ctx)
        rhs = M @ ((x[nq:] - x_prev[nq:]) / h) + plant.CalcBiasTerm(ctx) \
            - plant.CalcGravityGeneralizedForces(ctx) - self._B @ u
        out = np.zeros((len(self._frames), 3))
        for i in range(len(self._frames)):
            out[i] = np.linalg.solve(J_leg[i].T, rhs[self._leg_v[i]])
        return out
