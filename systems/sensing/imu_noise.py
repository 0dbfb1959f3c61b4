"""ImuNoise: a MEMS IMU's output on Drake's ideal Accelerometer and Gyroscope readings.

It reads the ideal readings (specific force a (m/s^2) and angular velocity w (rad/s), in the
sensor frame) every `sample_step` (the plant's step) and, every output `period` h (its output
data rate), holds their mean over the period (the decimation filter of a MEMS IMU: point
samples at 500 Hz alias the 1-2 ms impacts of a landing foot, and a kinematic-inertial
estimator integrating them drifted by ~5 mm of height per metre walked) with its errors:
    a_m = mean(a) + b_a + n_a,   w_m = mean(w) + b_w + n_w,
white noise of density sigma (the datasheet's, per sqrt(Hz)): n ~ N(0, sigma^2 / h) per output;
biases that drift as random walks, b <- b + N(0, sigma_b^2 h) per output (sigma_b per sqrt(s)),
from a turn-on bias drawn once, N(0, b0^2). Each output's draw comes from a generator seeded by
(seed, salt, k), so the readings are a pure function of the Context. Output k averages the samples
taken at (k - 1) h, ..., k h - sample_step and is emitted at the last of them, so a consumer
ticking at k h reads the mean over the period it is about to integrate up to.

Ports: inputs `acceleration` (3), `angular_velocity` (3) (the ideal sensors'); outputs
`measured_acceleration`, `measured_angular_velocity` (3 each, held; NaN until the first full
period). State (discrete): [a_m, w_m, b_a, b_w, the period's running sums (6)].
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.errors import ParameterError


@dataclasses.dataclass
class ImuParams:
    """A MEMS IMU of the BMI088 / ADIS16470 class (datasheet orders of magnitude)."""

    period: float = 0.002  # s, 500 Hz (the estimator's rate)
    accel_noise: float = 1.5e-3  # m/s^2/sqrt(Hz) (BMI088: 175 ug/sqrt(Hz) = 1.7e-3)
    gyro_noise: float = 2.5e-4  # rad/s/sqrt(Hz) (BMI088: 0.014 deg/s/sqrt(Hz) = 2.4e-4)
    accel_bias_walk: float = 1e-4  # m/s^2/sqrt(s)
    gyro_bias_walk: float = 1e-5  # rad/s/sqrt(s)
    accel_bias_initial: float = 0.02  # m/s^2, 1 sigma turn-on bias (~2 mg)
    gyro_bias_initial: float = 1e-3  # rad/s, 1 sigma turn-on bias (~0.06 deg/s)


class ImuNoise(LeafSystem):
    """Args: params (ImuParams), seed, sample_step (s): the ideal sensors' sampling (the plant's
    step; `period` a whole multiple of it)."""

    def __init__(self, params: ImuParams, seed: int, sample_step: float):
        super().__init__()
        self._p, self._seed = params, int(seed)
        self._a = self.DeclareVectorInputPort("acceleration", 3)
        self._w = self.DeclareVectorInputPort("angular_velocity", 3)
        rng = np.random.default_rng([self._seed, 0x1b1a5])
        b0 = np.concatenate([params.accel_bias_initial * rng.standard_normal(3),
                             params.gyro_bias_initial * rng.standard_normal(3)])
        self._n = int(round(params.period / sample_step))
        if self._n < 1 or abs(self._n * sample_step - params.period) > 1e-12:
            raise ParameterError(f"realism.imu.period = {params.period!r} is out of range: allowed a whole multiple "
                                 f"of the plant step {sample_step!r} s")
        self._h_s = float(sample_step)
        # No reading before the first full period (NaN: a consumer waits for it).
        self._x = self.DeclareDiscreteState(np.concatenate([np.full(6, np.nan), b0, np.zeros(6)]))
        self.DeclarePeriodicDiscreteUpdateEvent(sample_step, 0.0, self._Update)
        self.DeclareVectorOutputPort("measured_acceleration", 3,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[0:3]),
                                     {self.xd_ticket()})
        self.DeclareVectorOutputPort("measured_angular_velocity", 3,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[3:6]),
                                     {self.xd_ticket()})

    def _Update(self, context, discrete_state):
        p, h = self._p, self._p.period
        x = context.get_discrete_state(self._x).value().copy()
        x[12:15] += self._a.Eval(context)
        x[15:18] += self._w.Eval(context)
        j = int(round(context.get_time() / self._h_s))
        if (j + 1) % self._n == 0:  # the period's last sample: emit the mean with the errors
            k = (j + 1) // self._n
            n = np.random.default_rng([self._seed, 0x1A1, k]).standard_normal(12)
            b = x[6:12]
            x[0:3] = x[12:15] / self._n + b[0:3] + p.accel_noise / np.sqrt(h) * n[0:3]
            x[3:6] = x[15:18] / self._n + b[3:6] + p.gyro_noise / np.sqrt(h) * n[3:6]
            b[0:3] += p.accel_bias_walk * np.sqrt(h) * n[6:9]
            b[3:6] += p.gyro_bias_walk * np.sqrt(h) * n[9:12]
            x[12:18] = 0.0
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)
