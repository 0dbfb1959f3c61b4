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
`traction_fit` (the friction from slipping samples, or a lower bound, and the shear curve). No
true soil, no true state under `realistic`. Per step: one compiled call
(`estimator_step.estimator_sample`: the observer's inverse-dynamics pass on the legs, the
regressions, the state written in place); ~70 us a step with the pass and the rest as two calls
and numpy between them (105 with the plant's own inverse dynamics; 700 in numpy). Every
READ_PERIOD the estimate is packed by a second one (`estimator_step.pack_estimate`: an update
that packs, 101-109 us in a trot's loop with the packing in numpy, 31 us compiled).

Ports: inputs `state` (nq + nv), `actuation` (na), `contact` (4); outputs `soil_estimate` (60,
systems.soil.soil_estimate's layout; current at multiples of READ_PERIOD, 5 ms, held between) and `foot_forces` (12, N, world: the observer's forces).
State (Context, discrete): the last sample's state, the banks' coefficients, covariances,
residuals and counts, the friction statistics, and the two outputs.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.estimation.estimator_step import estimator_sample, pack_estimate
from locosoil.systems.estimation.foot_force_observer import FootForceObserver
from locosoil.systems.estimation.soil_regression import N_CANDIDATES, RegressionParams, initial_normal, regression_array
from locosoil.systems.estimation.traction_fit import (FIELDS as TRACTION_FIELDS, TractionParams, initial_traction,
                                                      traction_array)
from locosoil.systems.multibody.serial_leg import RobotLegs, SerialChainArrays
from locosoil.systems.soil.ground_frames import NoMap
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
        legs: the legs as serial_leg.SerialChainArrays takes them (LEG_NAMES order); None: the paper's.
    """

    def __init__(self, plant, period: float, terrain=None, params: RegressionParams = RegressionParams(),
                 traction: TractionParams = TractionParams(), feedback=None, legs=None):
        super().__init__()
        self._h, self._params, self._traction = period, params, traction
        self._pack_every = max(1, int(round(READ_PERIOD / period)))
        # u's state feedback K x moved from the period's end to its mean state: + (K / 2) (x_prev - x)
        self._half_feedback = np.zeros((0, 0)) if feedback is None else 0.5 * np.asarray(feedback, float)
        # The ratios |f_t| / f_n of feet carrying less than this are left out of the friction:
        # the observer's error (~10 N) over a light load is no ratio (N).
        weight = plant.CalcTotalMass(plant.CreateDefaultContext()) * 9.81  # N
        # and the usable traction's least load, of a trot's stance foot (N)
        self._loads = np.array([traction.load * weight / N_FEET, traction.usable_load * weight / 2])
        self._normal_prm, self._traction_prm = regression_array(params), traction_array(traction)
        self._grid, self._meta = NoMap()[0:2] if terrain is None else terrain.kernel_arrays()
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._nq, self._nx = nq, nq + nv
        self._chain, self._qi, self._vi = SerialChainArrays(plant, legs or RobotLegs(plant))
        self._observer = FootForceObserver(plant, legs)
        self._S = _layout(self._nx)
        self._at = np.array([self._S[k].start for k in ("x_prev", "theta", "R", "z", "J", "N", "Y", "misses",
                                                        "friction", "forces")] + [len(TRACTION_FIELDS)], np.int64)
        self._samples = np.zeros((N_FEET, 9))  # scratch of estimator_sample: leg_forces' [f, p_WF, v_WF]
        x0 = np.zeros(self._S["forces"].stop)
        x0[self._S["x_prev"]] = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
        theta, R = initial_normal(N_FEET, params.p0)[0:2]
        x0[self._S["theta"]], x0[self._S["R"]] = theta.ravel(), R.ravel()
        # the columns pack_estimate writes: ESTIMATE_KEYS' eight, the traction's six, the sample count; the width
        self._cols = np.array([F[k] for k in ("K_N", "damping", "n", "nonlinear", "normal_valid", "sd_K_rel",
                                              "sd_damping_rel", "sd_n", "mu", "mu_is_bound", "sd_mu", "shear_K",
                                              "usable_mu", "usable_is_bound", "samples")] + [FIELDS_PER_FOOT], np.int64)
        x0[self._S["friction"]] = initial_traction(N_FEET).ravel()
        pack_estimate(x0, self._at, self._S["estimate"].start, self._normal_prm, self._traction_prm, N_CANDIDATES,
                      self._cols)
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
        # Its kernels loaded now (two updates of a context of its own, the first only starts), not at a
        # run's first update (measured: 40-70 ms of a trot's first 50 ms).
        warm = self.CreateDefaultContext()
        self._state.FixValue(warm, x0[S["x_prev"]])
        self._actuation.FixValue(warm, np.zeros(plant.num_actuators()))
        self._contact.FixValue(warm, np.zeros(N_FEET))
        for _ in range(2):
            self._Update(warm, warm.get_mutable_discrete_state())

    def _Update(self, context, discrete_state):
        S = self._S
        # In place: Drake hands the update the current discrete state's values (a copy of them).
        xd = discrete_state.get_mutable_vector(self._xd).get_mutable_value()
        x = self._state.Eval(context)  # Eval gives its own writeable copy
        if xd[S["started"]][0] == 0.0:
            xd[S["x_prev"]], xd[S["started"]] = x, 1.0
            return
        o = self._observer
        estimator_sample(xd, self._at, x, self._actuation.Eval(context), self._half_feedback, self._h,
                         self._nq, self._chain, self._qi, self._vi, o.inertia, o.joint_terms, o.gravity, o.B_legs,
                         self._contact.Eval(context), self._grid, self._meta, self._normal_prm,
                         self._traction_prm, self._loads, N_CANDIDATES, self._samples)
        # The estimate is read at multiples of READ_PERIOD (the MPC's ticks, the logger): it is
        # packed by the update one period before each, which those reads see (a read at T sees
        # the update at T - h); the regressions themselves run every step.
        k = int(round(context.get_time() / self._h))
        if (k + 1) % self._pack_every == 0:
            pack_estimate(xd, self._at, S["estimate"].start, self._normal_prm, self._traction_prm, N_CANDIDATES,
                          self._cols)
