"""Push recovery by stepping: a push on the standing robot, held by the walking loop with a
StepTrigger (systems.locomotion.step_trigger), or by standing alone for comparison.

`PushRecoveryRun(terrain, impulse, direction_deg)` builds the scenario (the robot stands with the
gripper held in the trunk frame; at `push_time` an impulse along the horizontal `direction_deg`,
0 = forward (+x), 90 = left (+y), spread over 10 ms at the trunk's centre of mass), simulates it
and summarizes it in a PushResult. "Held": no fall, the trunk's tilt never above 10 deg, and by
the end the robot stands again: every foot down and the trunk slower than REST_SPEED from
`rest_time` on.
"""

import dataclasses
import math
from typing import Optional

import numpy as np

from locosoil.models.robots.spec import DEFAULT_ROBOT
from locosoil.analysis.outcome import metrics
from locosoil.analysis.outcome import walking_metrics as wm
from locosoil.diagrams.scenario.schema import Push, Scenario
from locosoil.diagrams.builders.walking import FALL_HEIGHT, SUCCESS_TILT_DEG, MakeWalkingLoop, SimulateWalk, WalkSettings
from locosoil.diagrams.scenario.robot import RobotFallHeight, ScenarioRobot
from locosoil.systems.locomotion.gait_schedule import GaitParams
from locosoil.systems.locomotion.step_trigger import StepTriggerParams
from locosoil.systems.locomotion.walking_leg_mpc import WalkCommand

REST_SPEED = 0.05  # m/s, the trunk's horizontal speed under which it is at rest
PUSH_TIME = 1.0  # s: the robot has stood 1 s (the walking loop's stand settles in 0.5 s)
RUN_AFTER_PUSH = 3.5  # s simulated after the push (a recovery takes 2-8 gait periods of 0.4 s)
DIRECTIONS_DEG = tuple(range(0, 360, 45))  # the 8 horizontal directions of the margins


@dataclasses.dataclass
class PushResult:
    terrain: str
    impulse: float  # N s
    direction_deg: float  # horizontal, 0 = +x (forward), 90 = +y (left)
    stepping: bool  # the StepTrigger was in the loop
    held: bool
    fell: bool
    step_start: Optional[float]  # s after the push the steps started (None: no step)
    steps: int  # lift-offs after the push
    rest_time: Optional[float]  # s after the push from which the robot stands still (None: not by the end)
    displacement: float  # m, the trunk's horizontal travel from the push to the end
    trunk_speed_max: float  # m/s, horizontal, after the push
    trunk_tilt_max_deg: float
    ee_deviation_max: float  # m, the gripper's distance from its point in the trunk frame, after the push
    mpc_solve_ms_p99: float
    realtime_factor: float
    failure: Optional[str] = None
    robot: str = DEFAULT_ROBOT  # the robot spec (a built-in name or a spec file)

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


def PushScenario(terrain: str, impulse: float, direction_deg: float, push_time: float = PUSH_TIME,
                 run_after: float = RUN_AFTER_PUSH) -> Scenario:
    a = math.radians(direction_deg)
    return Scenario(terrain=terrain, duration=push_time + run_after,
                    push=Push(impulse=float(impulse), direction=[math.cos(a), math.sin(a), 0.0], time=push_time,
                              duration=0.01))


def PushSettings(stepping: bool = True, trigger: StepTriggerParams = None) -> WalkSettings:
    """The walking loop standing still (zero command), its trot's clock started by a StepTrigger
    (stepping) or never (standing alone)."""
    return WalkSettings(gait=GaitParams(gait="trot", start_time=math.inf, stop_time=math.inf),
                        command=WalkCommand(speed=0.0, lateral=0.0, yaw_rate=0.0),
                        step_trigger=(trigger or StepTriggerParams()) if stepping else None)


def PushRecoveryRun(terrain: str, impulse: float, direction_deg: float, stepping: bool = True,
                    scenario: Scenario = None) -> tuple:
    """Returns (PushResult, logs). `scenario` overrides the default PushScenario (its push is used)."""
    scenario = scenario or PushScenario(terrain, impulse, direction_deg)
    diagram, info, loggers, _ = MakeWalkingLoop(scenario, PushSettings(stepping))
    plant, _, logs, failure, wall = SimulateWalk(diagram, loggers, scenario.duration,
                                                 fall_height=RobotFallHeight(ScenarioRobot(scenario), FALL_HEIGHT))
    times, state = logs["state"].sample_times(), logs["state"].data()
    contact = logs["contact"].data()
    t_push = scenario.push.time
    after = times >= t_push
    nq = plant.num_positions()
    speed = np.hypot(state[nq + 3], state[nq + 4])
    tilt = float(np.degrees(metrics.trunk_tilt(state[0:4])).max())
    lifts = np.sum((contact[:, :-1] > 0.5) & (contact[:, 1:] < 0.5) & after[None, 1:])
    step_start = None
    if "gait_clock" in logs:
        starts = logs["gait_clock"].data()[0]
        fired = np.isfinite(starts) & after
        step_start = float(starts[fired][0] - t_push) if fired.any() else None
    moving = (speed > REST_SPEED) | np.any(contact < 0.5, axis=0)
    rest_time = None
    if failure is None and not moving[-1]:
        last = int(np.nonzero(moving)[0][-1]) if moving.any() else 0
        rest_time = max(float(times[min(last + 1, len(times) - 1)] - t_push), 0.0)
    k0 = int(np.searchsorted(times, t_push))
    ee_max, _, _ = wm.end_effector_deviation(plant, state[:, k0:], "trunk")  # from where it was at the push
    ms = logs["leg_status"].data()[1][logs["leg_status"].sample_times() > 0]
    held = failure is None and tilt <= SUCCESS_TILT_DEG and rest_time is not None
    result = PushResult(
        terrain=info.soil.name, impulse=float(scenario.push.impulse), direction_deg=float(direction_deg),
        stepping=stepping, held=bool(held), fell=failure is not None, step_start=step_start, steps=int(lifts),
        rest_time=rest_time, displacement=float(np.hypot(*(state[4:6, -1] - state[4:6, k0]))),
        trunk_speed_max=float(speed[after].max()), trunk_tilt_max_deg=tilt, ee_deviation_max=ee_max,
        mpc_solve_ms_p99=metrics.percentile(ms, 99), realtime_factor=float(times[-1] / wall) if wall > 0 else math.inf,
        failure=failure, robot=scenario.robot)
    return result, {"plant": plant, "times": times, "state": state, "contact": contact,
                    "contact_state": logs["contact_state"].data()}
