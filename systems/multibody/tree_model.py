"""The arrays that systems/multibody/floating_tree.py's kernels take, read from a MultibodyPlant
(its floating base, revolute joints and welds; the bodies' default parameters), and the soil's
mobility terms from them (`FeetMobility`).
"""

import numpy as np
from pydrake.multibody.tree import JointIndex

from locosoil.models.errors import ParameterError
from locosoil.systems.multibody.floating_tree import BASE, REVOLUTE, TREE_WIDTH, WELD, feet_mobility_terms


def _Pose(X):
    return np.r_[X.rotation().matrix().ravel(), X.translation()]


def TreeArrays(plant):
    """(tree (nb x TREE_WIDTH), parent, kind, qi, vi (nb each, int: the parent's row, BASE /
    REVOLUTE / WELD, the joint's q and v index or -1), body indices (nb)) of the plant's floating
    tree, parents before children (the base first). Bodies welded to the world are not in it."""
    inboard = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(JointIndex(int(j)))
        inboard[int(joint.child_body().index())] = joint
    floating = [jt for jt in inboard.values() if jt.type_name() == "quaternion_floating"]
    if len(floating) != 1:
        raise ParameterError(f"plant: {len(floating)} quaternion floating joints; allowed exactly one (the base)")
    base = floating[0]
    for frame in (base.frame_on_parent(), base.frame_on_child()):
        if not frame.GetFixedPoseInBodyFrame().IsExactlyIdentity():
            raise ParameterError(f"joint {base.name()!r}: its frames must be its bodies' own; allowed identity poses")
    children = {}
    for body, joint in inboard.items():
        children.setdefault(int(joint.parent_body().index()), []).append(body)
    order = [int(base.child_body().index())]
    k = 0
    while k < len(order):
        order += sorted(children.get(order[k], []))
        k += 1
    row = {b: i for i, b in enumerate(order)}
    nb = len(order)
    tree = np.zeros((nb, TREE_WIDTH))
    parent, kind, qi, vi = (np.full(nb, -1, np.int64) for _ in range(4))
    for i, b in enumerate(order):
        joint = inboard[b]
        body = plant.get_body(joint.child_body().index())
        if i > 0:
            parent[i] = row[int(joint.parent_body().index())]
            tree[i, 0:12] = _Pose(joint.frame_on_parent().GetFixedPoseInBodyFrame())
            tree[i, 12:24] = _Pose(joint.frame_on_child().GetFixedPoseInBodyFrame().inverse())
            if joint.type_name() == "revolute":
                kind[i], qi[i], vi[i] = REVOLUTE, joint.position_start(), joint.velocity_start()
                tree[i, 24:27] = joint.revolute_axis()
            elif joint.type_name() == "weld":  # its fixed X_FM folded into X_PF
                kind[i] = WELD
                tree[i, 0:12] = _Pose(joint.frame_on_parent().GetFixedPoseInBodyFrame() @ joint.X_FM())
            else:
                raise ParameterError(f"joint {joint.name()!r} is a {joint.type_name()} joint: allowed revolute or weld "
                                     "below the floating base")
        else:
            kind[i] = BASE
        M = body.default_spatial_inertia()
        m, c = M.get_mass(), M.get_com()
        I_Bo = M.CalcRotationalInertia().CopyToFullMatrix3()
        tree[i, 27] = m
        tree[i, 28:31] = c
        tree[i, 31:40] = (I_Bo - m * (c @ c * np.eye(3) - np.outer(c, c))).ravel()
    return tree, parent, kind, qi, vi, np.array(order, np.int64)


def FootPoints(plant, feet, bodies):
    """(rows (4, int): each foot's body row in the tree, points (4 x 3, m): the foot point in that
    body) of `feet`: Frames (their origins) or (Frame, point in it) pairs; `bodies`: TreeArrays'."""
    rows, points = np.zeros(len(feet), np.int64), np.zeros((len(feet), 3))
    where = {int(b): i for i, b in enumerate(bodies)}
    for k, f in enumerate(feet):
        frame, p = f if isinstance(f, tuple) else (f, np.zeros(3))
        rows[k] = where[int(frame.body().index())]
        points[k] = frame.GetFixedPoseInBodyFrame().multiply(np.asarray(p, float))
    return rows, points


class FeetMobility:
    """The soil's mobility terms of `plant` for `feet` (Frames, or (Frame, point) pairs), compiled:
    `mobility(x)` is soil_reference.feet_mobility(plant, ..., x) (float) to 1e-12."""

    def __init__(self, plant, feet):
        tree, parent, kind, qi, vi, bodies = TreeArrays(plant)
        rows, points = FootPoints(plant, feet, bodies)
        gravity = np.array(plant.gravity_field().gravity_vector(), float)
        B = np.ascontiguousarray(plant.MakeActuationMatrix())
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self.arrays = (tree, parent, kind, qi, vi, gravity, rows, points, B)  # feet_mobility_terms' after nv
        m = 3 * len(feet)
        self.size = 1 + m * m + m * B.shape[1] + m

    def __call__(self, x) -> np.ndarray:
        out = np.empty(self.size)
        feet_mobility_terms(np.asarray(x, float), self._nq, self._nv, *self.arrays, out)
        return out
