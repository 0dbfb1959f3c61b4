"""Eq. 4's implicit step solves the law where the step ends, f = F(p+, u+), with the friction cap
inside the solve (systems/soil/soil_kernel.py: newton_row, cap_in_solve).

The feet land at 0.1-1 m/s on gravel with eq. 4 (n = 1.3), whose damper lambda d^n d_dot is stiff
(lambda from Table I's B_N at the static sinkage, 0.12 mm: 24 B_N at 1.4 mm), half of them with a
shear velocity of up to 2 m/s. From the kernel's forces f and the step's mobility terms, the feet's
end-of-step velocities u+ = u_free+ + h W f and points p+ = p + h u+ are rebuilt here, and the law
is evaluated there by `soil_law` (not the kernel):
- every foot the solve keeps in contact has the law's normal force at (p+, u+) to 1e-6 of the
  force. Measured on these draws: 1.5e-14 at most; the single pass linearized at the step's start
  (before the Newton passes) missed by a median 2.3 %, up to 282 %, on 70 of its 71 feet (a walking
  trot on this soil then fell at 1.75 s after 5-30 kN landings);
- a sticking foot's shear is the anchor spring-damper's at (p+, u+), a sliding foot's lies on the
  cone |f_t| = mu f_z, and the draws hold both kinds.
Feet that the solve releases in the soil (8 of 79 here, as many as before the passes: the release
rule is unchanged) are not checked. Tolerance 1e-6 of the force: the passes stop when two agree to
1e-9 of the force.
"""

import numpy as np
import pytest

from locosoil.diagrams.builders.station import MakeStation
from locosoil.diagrams.scenario.schema import LoadScenario, Scenario
from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.control.joint_pd_controller import StaticBalance
from locosoil.systems.soil.contact_state import foot_position
from locosoil.systems.soil.soil_kernel import BRANCH_SPEED
from locosoil.systems.soil.soil_law import normal_force


def test_eq4_landing_feet_meet_the_law_where_the_step_ends(rng):
    s = LoadScenario(scenario_text="{soil: {law: nonlinear, n: 1.3}}", defaults=Scenario(terrain="gravel"))
    station, info = MakeStation(s)
    context = station.CreateDefaultContext()
    plant, soil = station.GetSubsystemByName("plant"), station.GetSubsystemByName("soil")
    law, h = soil.law, soil.time_step
    u0 = StaticBalance(plant, plant.CreateDefaultContext())[0]
    x0 = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    nq, na = plant.num_positions(), plant.num_actuators()
    kinds = {"sticking": 0, "sliding": 0, "released": 0}
    for trial in range(30):
        x = x0.copy()
        x[6] -= rng.uniform(0.2e-3, 1.5e-3)  # the feet 0.2-1.5 mm in
        x[7:25] += rng.normal(scale=0.01, size=18)
        x[nq + 5] = -rng.uniform(0.1, 1.0)  # the trunk, and with it the feet, going down at 0.1-1 m/s
        x[nq + 3] = rng.uniform(-2.0, 2.0) * (trial % 2)  # half of them with a shear velocity
        u = u0 + rng.normal(scale=5.0, size=na)
        pc = plant.GetMyMutableContextFromRoot(context)
        plant.SetPositionsAndVelocities(pc, x)
        station.GetInputPort("actuation").FixValue(context, u)
        sc = soil.GetMyMutableContextFromRoot(context)
        mob = soil.CalcMobility(x)
        sc.SetDiscreteState(1, mob)
        cs = soil.GetOutputPort("contact_state").Eval(sc)  # the anchors within 1 mm of the feet
        sc.SetDiscreteState(0, np.concatenate([[*(foot_position(cs, leg)[:2] + rng.normal(scale=1e-3, size=2)), 0.0]
                                               for leg in LEG_NAMES]))
        sol = soil._scratch
        soil.StepValues(sc)  # the step's solve into sol (and the next anchors)
        anchors = sc.get_discrete_state(0).CopyToVector()  # the anchors the step started from
        W = mob[1:145].reshape(12, 12)
        JB = mob[145:145 + 12 * na].reshape(12, na)
        r0 = mob[145 + 12 * na:145 + 12 * na + 12]
        p, v, f = sol.out[:, 3:6], sol.out[:, 6:9], sol.out[:, 0:3]
        u_end = (v.ravel() + h * (JB @ u + r0) + h * W @ f.ravel()).reshape(4, 3)
        for i, leg in enumerate(LEG_NAMES):
            if p[i, 2] >= 0.0:
                continue
            if f[i, 2] == 0.0:  # released: its free motion, under the others' forces, leaves the law's cone
                kinds["released"] += 1
                continue
            d, d_dot = -(p[i, 2] + h * u_end[i, 2]), -u_end[i, 2]
            loading = d_dot > 0.0 if abs(d_dot) > BRANCH_SPEED else v[i, 2] < 0.0
            assert abs(f[i, 2] - normal_force(law, d, d_dot, loading)) <= 1e-6 * f[i, 2], (leg, trial)
            shear = np.hypot(f[i, 0], f[i, 1])
            if sol.slipping[i]:
                kinds["sliding"] += 1
                assert abs(shear - law.mu * f[i, 2]) <= 1e-9 * f[i, 2]
            else:
                kinds["sticking"] += 1
                spring = [-law.K_H * (p[i, k] + h * u_end[i, k] - anchors[3 * i + k]) - law.B_H * u_end[i, k]
                          for k in (0, 1)]
                np.testing.assert_allclose(f[i, 0:2], spring, rtol=0, atol=1e-6 * f[i, 2])
                assert shear <= law.mu * f[i, 2] * (1 + 1e-12)
    assert kinds["sticking"] > 0 and kinds["sliding"] > 0, kinds


@pytest.mark.slow
def test_a_trot_on_gravel_with_eq4_holds():
    """The soil-estimation suite's gravel eq. 4 case (diagrams/experiments/soil_learning.py: 3 s of
    trot at 0.5 m/s from 0.5 s, the learnt soil): it fell at 1.75 s (tilt 140 deg) before the
    Newton passes. Measured after: no fall, speed -0.36 %; bound: the walking target, 5 %."""
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan
    from locosoil.diagrams.experiments.soil_learning import GAIT_START, TROT_SPEED, TROT_TIME
    from locosoil.diagrams.scenario.schema import SoilOverrides

    walk, total = WalkPlan("trot", TROT_SPEED, duration=TROT_TIME, start_time=GAIT_START)
    r, _ = RunWalk(Scenario(terrain="gravel", soil=SoilOverrides(law="nonlinear", n=1.3), duration=total), walk)
    assert not r.fell, r.failure
    assert abs(r.speed_error) <= 0.05
