"""SoilEstimator: each foot's soil, learnt online from what the robot senses.

Every `period` (the plant step, 0.5 ms: the soil's damper acts within the first millisecond of a
touchdown) it reads
- `state`: the robot's state as the robot knows it (its estimator and encoders under the
  realistic preset; the plant's state under the ideal one, where exact state is allowed),
- `actuation`: the joint torques applied over the last period (N m, actuation order),
- `contact`: the feet in stance (the swing controller's touchdown detection, LEG_NAMES order),
and per foot in stance
- the ground force f_i from the joint torques and the model (`foot_force_observer`), held over
  the period just ended;
- the sinkage along the surface normal below the ground the robot sees (`terrain`: its height
  map, or flat at z = 0), d = (h(x, y) - z) n_z, and its rate d_dot = -n . v_WF, at the period's
  end (the soil's implicit step evaluates its law there);
- the force's normal and tangential parts, and whether the foot slides (tangential speed);
and runs the regressions of `soil_regression` (the normal law by a bank of RLS) and
`traction_fit` (the friction from slipping samples, or a lower bound, and the shear curve). No true soil, no true state under `realistic`.

Ports: inputs `state` (nq + nv), `actuation` (na), `contact` (4); outputs `soil_estimate` (60,
systems.soil.soil_estimate's layout; current at multiples of READ_PERIOD, 5 ms, held between) and `foot_forces` (12, N, world: the observer's forces).
State (Context, discrete): the last sample's state, the banks' coefficients, covariances,
residuals and counts, the friction statistics, and the two outputs.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from locosoil.models.robots.robot import LEG_JOINTS, LEG_NAMES, foot_frame_name, leg_joint_name
from locosoil.systems.estimation.foot_force_observer import FootForceObserver
from locosoil.systems.estimation.soil_regression import (N_CANDIDATES, RegressionParams, initial_normal,
                                                         normal_estimate, reset_changed, update_force_scale,
                                                         update_normal)
from locosoil.systems.estimation.traction_fit import (FIELDS as TRACTION_FIELDS, TractionParams, initial_traction,
                                                      traction_estimate, update_traction)
from locosoil.systems.sensing.terrain_view import gradient, height
from locosoil.systems.soil.soil_estimate import ESTIMATE_SIZE, F, FIELDS_PER_FOOT

N_FEET = len(LEG_NAMES)
READ_PERIOD = 0.005  # s: the `soil_estimate` output is current at multiples of this (held between)


def _layout(nx: int) -> dict:
    sizes = dict(x_prev=nx, started=1, theta=N_FEET * N_CANDIDATES * 2, R=N_FEET * N_CANDIDATES * 4, z=N_FEET * N_CANDIDATES * 2,
                 J=N_FEET * N_CANDIDATES, N=N_FEET, Y=N_FEET, misses=N_FEET, friction=N_FEET * len(TRACTION_FIELDS),
                 estimate=ESTIMATE_SIZE, forces=3 * N_FEET)
    out, start = {}, 0
    for k, n in sizes.items():
        out[k] = slice(start, start + n)
        start += n
    return out


class SoilEstimator(LeafSystem):
    """See the module docstring.

    Args:
        plant: the robot model the robot believes (the controllers' plant).
        period: s, the sample period (the plant step).
        terrain: the ground's shape as the robot sees it (terrain_view), or None: flat at z = 0.
        params: RegressionParams (the normal law).
        traction: TractionParams (the friction and the shear curve).
        feedback: the state-feedback matrix K (na x nx) inside the `actuation` it reads, u = u0 +
            K x evaluated continuously (the whole-body command's joint damping and wrist PD): the
            sample at the period's end is moved to the period's mean state. None: the actuation
            is held over the period (an actuator model's output).
    """

    def __init__(self, plant, period: float, terrain=None, params: RegressionParams = RegressionParams(),
                 traction: TractionParams = TractionParams(), feedback=None):
        super().__init__()
        self._h, self._terrain, self._params, self._traction = period, terrain, params, traction
        self._pack_every = max(1, int(round(READ_PERIOD / period)))
        self._feedback = None if feedback is None else np.asarray(feedback, float)
        # The ratios |f_t| / f_n of feet carrying less than this are left out of the friction:
        # the observer's error (~10 N) over a light load is no ratio (N).
        weight = plant.CalcTotalMass(plant.CreateDefaultContext()) * 9.81  # N
        self._friction_load = traction.load * weight / N_FEET
        self._heavy_load = traction.usable_load * weight / 2  # N, of a trot's stance foot
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._nq, self._nx = nq, nq + nv
        leg_v = [[plant.GetJointByName(leg_joint_name(l, j)).velocity_start() for j in LEG_JOINTS] for l in LEG_NAMES]
        self._observer = FootForceObserver(plant, [foot_frame_name(l) for l in LEG_NAMES], leg_v)
        self._S = _layout(self._nx)
        x0 = np.zeros(self._S["forces"].stop)
        x0[self._S["x_prev"]] = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
        theta, R, z, J, N = initial_normal(N_FEET, params.p0)
        x0[self._S["theta"]], x0[self._S["R"]] = theta.ravel(), R.ravel()
        x0[self._S["estimate"]] = self._Pack(normal_estimate(theta, R, J, N, params),
                                             *traction_estimate(initial_traction(N_FEET), traction), N)
        self._xd = self.DeclareDiscreteState(BasicVector(x0))
        self._state = self.DeclareVectorInputPort("state", self._nx)
        self._actuation = self.DeclareVectorInputPort("actuation", plant.num_actuators())
        self._contact = self.DeclareVectorInputPort("contact", N_FEET)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Update)
        S = self._S
        self.DeclareVectorOutputPort("soil_estimate", ESTIMATE_SIZE,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._xd).value()[S["estimate"]]),
                                     {self.discrete_state_ticket(self._xd)})
        self.DeclareVectorOutputPort("foot_forces", 3 * N_FEET,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._xd).value()[S["forces"]]),
                                     {self.discrete_state_ticket(self._xd)})

    @staticmethod
    def _Pack(normal, mu, is_bound, sd_mu, shear_K, usable, usable_is_bound, N) -> np.ndarray:
        out = np.zeros((N_FEET, FIELDS_PER_FOOT))
        for field, key in (("K_N", "K"), ("damping", "damping"), ("n", "n"), ("nonlinear", "nonlinear"),
                           ("normal_valid", "valid"), ("sd_K_rel", "sd_K"), ("sd_damping_rel", "sd_b"),
                           ("sd_n", "sd_n")):
            out[:, F[field]] = normal[key]
        out[:, F["mu"]], out[:, F["mu_is_bound"]], out[:, F["sd_mu"]] = mu, is_bound.astype(float), sd_mu
        out[:, F["shear_K"]], out[:, F["samples"]] = shear_K, N
        out[:, F["usable_mu"]], out[:, F["usable_is_bound"]] = usable, usable_is_bound.astype(float)
        return np.nan_to_num(out.ravel(), posinf=1e9)

    def _Surface(self, p):
        """(d (4, m), normals (4 x 3)) of the foot points p (4 x 3) below the ground seen."""
        d, normals = np.zeros(N_FEET), np.zeros((N_FEET, 3))
        for i in range(N_FEET):
            gx, gy = gradient(self._terrain, p[i, 0], p[i, 1])
            n = np.array([-gx, -gy, 1.0])
            n /= np.linalg.norm(n)
            d[i] = (height(self._terrain, p[i, 0], p[i, 1]) - p[i, 2]) * n[2]
            normals[i] = n
        return d, normals

    def _Update(self, context, discrete_state):
        S, prm = self._S, self._params
        xd = context.get_discrete_state(self._xd).value().copy()
        x = self._state.Eval(context)
        if xd[S["started"]][0] == 0.0:
            xd[S["x_prev"]], xd[S["started"]] = x, 1.0
            discrete_state.get_mutable_vector(self._xd).SetFromVector(xd)
            return
        kin = self._observer.kinematics(x)
        x_prev, u = xd[S["x_prev"]], np.array(self._actuation.Eval(context))
        if self._feedback is not None:  # the state-feedback part of u, averaged over the period
            u += self._feedback @ (0.5 * (x_prev + x) - x)
        f = self._observer.forces(x_prev, np.array(x), u, self._h, kin.J_leg)
        d, normals = self._Surface(kin.p)
        d_dot = -np.einsum("ij,ij->i", normals, kin.v)
        f_n = np.einsum("ij,ij->i", normals, f)
        f_t = np.linalg.norm(f - f_n[:, None] * normals, axis=1)
        v_t = np.linalg.norm(kin.v + d_dot[:, None] * normals, axis=1)
        stance = self._contact.Eval(context) > 0.5
        # A sliding foot is left out of the normal law: the soil's step caps its shear after its
        # implicit solve, so its normal force is not the law's at the step's end.
        active = stance & (f_n > prm.min_force) & (d > 0.0) & (v_t <= self._traction.slip_speed)
        shape = (N_FEET, N_CANDIDATES)
        theta, R, z, J, N, misses = reset_changed(
            xd[S["theta"]].reshape(shape + (2,)), xd[S["R"]].reshape(shape + (2, 2)), xd[S["z"]].reshape(shape + (2,)),
            xd[S["J"]].reshape(shape), xd[S["N"]], xd[S["misses"]], active, d, d_dot, f_n, prm)
        Y = update_force_scale(np.where(N > 0, xd[S["Y"]], 0.0), active, f_n, prm)  # a reset bank: afresh
        theta, R, z, J, N = update_normal(theta, R, z, J, N, active, d, d_dot, f_n, prm)
        xd[S["misses"]], xd[S["Y"]] = misses, Y
        fr = update_traction(xd[S["friction"]].reshape(N_FEET, -1), stance, f_n > self._friction_load,
                             f_n, f_t, v_t, kin.p[:, 0:2], self._traction, f_n > self._heavy_load)
        xd[S["theta"]], xd[S["R"]], xd[S["z"]], xd[S["J"]], xd[S["N"]] = theta.ravel(), R.ravel(), z.ravel(), J.ravel(), N
        xd[S["friction"]] = fr.ravel()
        # The estimate is read at multiples of READ_PERIOD (the MPC's ticks, the logger): it is
        # packed by the update one period before each, which those reads see (a read at T sees
        # the update at T - h); the regressions themselves run every step.
        k = int(round(context.get_time() / self._h))
        if (k + 1) % self._pack_every == 0:
            xd[S["estimate"]] = self._Pack(normal_estimate(theta, R, J, N, prm, Y), *traction_estimate(fr, self._traction), N)
        xd[S["forces"]] = f.ravel()
        xd[S["x_prev"]] = x
        discrete_state.get_mutable_vector(self._xd).SetFromVector(xd)
