"""The arm's workspace of any robot spec, standing: where its shoulder is, whether a target can be
reached (numerical inverse kinematics with Drake's `InverseKinematics`, the trunk and legs held in
the standing pose), and the Table-III-style targets of a robot (the paper's twelve, scaled into its
arm's workspace).

The standing pose is the station's: the floating body level at (0, 0) and at the spec's standing
height (the feet's spheres on z = 0). The shoulder is the arm's first joint's origin (its frame on
the child body) there.
"""

import numpy as np

from locosoil.models.errors import ParameterError
from locosoil.models.robots.robot import END_EFFECTOR

IK_TOLERANCE = 1e-6  # m, per axis: the end-effector point at the target
IK_ANGLE_TOLERANCE = 1e-4  # rad: the end-effector frame at a target orientation
IK_SEEDS = 8  # attempts: the standing pose, then seeded draws within the arm's joint limits
NEAREST_FRACTION = 0.11  # of the reach: the paper robot's 0.2 m of its 1.8 m
FARTHEST_FRACTION = 0.95  # of the reach


class StandingArm:
    """A robot spec's plant standing, with what the workspace needs of it (`model_error`: the
    controllers' perturbed model of it, loader.AddRobotFromSpec's; None: the spec's)."""

    def __init__(self, spec, model_error=None):
        from pydrake.math import RigidTransform

        from locosoil.models.robots.loader import ArmReach, StandingHeight, StandingPlant

        self.spec = spec
        self.plant, ctx, self.model = StandingPlant(spec, model_error=model_error)
        body = self.plant.GetBodyByName(spec.floating_body)
        self.height = StandingHeight(self.plant, ctx, spec, self.model)
        self.plant.SetFloatingBaseBodyPoseInWorldFrame(ctx, body, RigidTransform([0.0, 0.0, self.height]))
        self.context = ctx
        self.joints = [self.plant.GetJointByName(j) for j in spec.arm.joints]
        self.shoulder = self.joints[0].frame_on_child().CalcPoseInWorld(ctx).translation().copy()
        self.reach = ArmReach(self.plant, ctx, spec, self.model)

    def end_effector(self, q_arm=None) -> np.ndarray:
        """p_W (m) of the end-effector point at arm angles q_arm (default: the standing pose's)."""
        ctx = self.context.Clone()
        if q_arm is not None:
            for j, q in zip(self.joints, q_arm):
                j.set_angle(ctx, float(q))
        return self.plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(ctx).translation().copy()

    def solve_ik(self, target, R_WT=None):
        """Arm angles (rad, base to wrist) that put the end-effector point at `target` (m, world)
        within IK_TOLERANCE (and, given R_WT (3 x 3), its frame at that orientation within
        IK_ANGLE_TOLERANCE), the trunk and legs in the standing pose; None when no attempt does."""
        from pydrake.multibody.inverse_kinematics import InverseKinematics
        from pydrake.solvers import Solve

        plant, ctx = self.plant, self.context
        q0 = plant.GetPositions(ctx)
        arm = [j.position_start() for j in self.joints]
        lo = np.array([j.position_lower_limits()[0] for j in self.joints])
        hi = np.array([j.position_upper_limits()[0] for j in self.joints])
        rng = np.random.default_rng(0)
        target = np.asarray(target, float)
        fixed = [i for i in range(plant.num_positions()) if i not in arm]  # the trunk and legs, standing
        for attempt in range(IK_SEEDS):
            ik = InverseKinematics(plant, with_joint_limits=True)
            q = ik.q()
            prog = ik.get_mutable_prog()
            prog.AddBoundingBoxConstraint(q0[fixed], q0[fixed], q[fixed])
            ik.AddPositionConstraint(plant.GetFrameByName(END_EFFECTOR), np.zeros(3), plant.world_frame(),
                                     target - IK_TOLERANCE, target + IK_TOLERANCE)
            if R_WT is not None:
                from pydrake.math import RotationMatrix

                ik.AddOrientationConstraint(plant.world_frame(), RotationMatrix(np.asarray(R_WT, float)),
                                            plant.GetFrameByName(END_EFFECTOR), RotationMatrix(), IK_ANGLE_TOLERANCE)
            seed = q0.copy()
            if attempt:
                seed[arm] = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
            prog.AddQuadraticErrorCost(1e-3 * np.eye(len(arm)), q0[arm], q[arm])  # near the standing pose
            result = Solve(prog, seed)
            if result.is_success():
                return result.GetSolution(q)[arm]
        return None

    def check_reachable(self, target, field: str = "target", R_WT=None, rpy_deg=None):
        """Raises ParameterError (one line) when `target` (m, world) is nearer the shoulder than
        NEAREST_FRACTION of the reach, farther than FARTHEST_FRACTION of it, or the inverse
        kinematics finds no arm pose that reaches it (with the end-effector frame at R_WT, given
        as `rpy_deg` in the message, when R_WT is given)."""
        target = np.asarray(target, float)
        shown = [round(float(x), 6) for x in target]
        dist = float(np.linalg.norm(target - self.shoulder))
        lo, hi = NEAREST_FRACTION * self.reach, FARTHEST_FRACTION * self.reach
        where = f"{dist:.3f} m from the shoulder at {np.round(self.shoulder, 4).tolist()}"
        if not lo <= dist <= hi:
            raise ParameterError(f"{field} = {shown} is unreachable by robot {self.spec.name}: {where}; "
                                 f"allowed {lo:.3f} to {hi:.3f} m")
        if R_WT is not None and self.solve_ik(target, R_WT) is None:
            raise ParameterError(f"target_rpy = {list(rpy_deg)} is unreachable at {field} = {shown} by robot "
                                 f"{self.spec.name}: no arm pose within its joint limits turns the gripper so; "
                                 "allowed an orientation the inverse kinematics solves")
        if R_WT is None and self.solve_ik(target) is None:
            raise ParameterError(f"{field} = {shown} is unreachable by robot {self.spec.name}: {where}, "
                                 "and no arm pose within its joint limits reaches it; allowed a target the inverse "
                                 "kinematics solves")


def ScaledTargets(arm: StandingArm, paper_targets, paper_shoulder, paper_reach: float) -> np.ndarray:
    """The paper's targets (n x 3, m) moved into `arm`'s workspace: each one's offset from the
    paper robot's standing shoulder, scaled by the ratio of the reaches, from this robot's."""
    offsets = np.asarray(paper_targets, float) - np.asarray(paper_shoulder, float)
    return arm.shoulder + (arm.reach / paper_reach) * offsets
