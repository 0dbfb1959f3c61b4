"""The reference path of SoilContactForce (soil_contact_force.py): the float system without the
kernel, fixed anchors (a linearization's), and the AutoDiffXd instance. Its methods, mixed into the
system's class, compute the solution with Drake's Jacobians and the plain-Python law
(soil_reference.py) and keep the anchors as discrete state updated every step; the kernel path must
agree with it to 1e-12 (tests/test_soil_system.py). The paper robot's legs only (LegChain).
"""

import numpy as np

from locosoil.systems.multibody.autodiff_linalg import value_of
from locosoil.systems.multibody.leg_kinematics import foot_kinematics
from locosoil.systems.soil.soil_reference import feet_jacobian, reference_forces


class ReferencePath:
    """SoilContactForce's reference-path callbacks (a mixin of its LeafSystem class)."""

    def _FeetJacobian(self, ctx):
        return feet_jacobian(self._plant, ctx, self._feet)

    def _Mobility(self, context, x):
        """(W, J M^-1 B, J M^-1 (tau_g - C v)) as matrices."""
        mob = self._MobilityVector(context, x)
        m = 3 * len(self._feet)
        a, b, c = self._mob_slices
        return mob[a].reshape(m, m), mob[b].reshape(m, self._na), mob[c]

    def _CalcGeneralizedForces(self, context, output):
        """The reference path's generalized force: J^T f through Drake's Jacobians."""
        sol = self._solution.Eval(context)
        x = self._state_port.Eval(context)
        if self._float:
            self._plant.SetPositionsAndVelocities(self._ctx, x)
            J = self._FeetJacobian(self._ctx)
            f = np.array(sol.force, float).ravel()
        else:
            self._plant_T.SetPositionsAndVelocities(self._ctx_T, x)
            J = feet_jacobian(self._plant_T, self._ctx_T, self._feet_T, floating=False)
            f = np.array([v for fi in sol.force for v in fi], dtype=object)
        output.SetFromVector(J.T.dot(f))

    def _CalcSolution(self, context, abstract):
        sol = abstract.get_mutable_value()
        x_np = self._state_port.Eval(context)
        if self._fixed_anchors is not None:
            anchors = self._fixed_anchors
        else:
            anchors = context.get_discrete_state(self._anchor_index).CopyToVector().tolist()
        sol.p, sol.u = foot_kinematics(self._chains, x_np.tolist(), self._nq, self._sin, self._cos)
        sol.force, sol.slipping = reference_forces(
            self._law, self._h, self._implicit, sol.p, sol.u, anchors,
            lambda: self._Mobility(context, x_np), lambda: self._actuation_port.Eval(context), self._float)

    def _InitializeAnchors(self, context, discrete_state):
        sol = self._solution.Eval(context)
        a = discrete_state.get_mutable_vector(self._anchor_index)
        for i in range(len(self._feet)):
            a.SetAtIndex(3 * i, sol.p[i][0])
            a.SetAtIndex(3 * i + 1, sol.p[i][1])
            a.SetAtIndex(3 * i + 2, 0.0 * sol.p[i][0])
        if self._stateful_mobility:
            discrete_state.get_mutable_vector(self._mobility_index).SetFromVector(
                self.CalcMobility(self._state_port.Eval(context)))

    def _UpdateAnchors(self, context, discrete_state):
        # Drake hands the update a copy of the current discrete state: only changes are written.
        sol = self._solution.Eval(context)
        P, slipping = sol.p, sol.slipping
        moved = [i for i in range(len(P)) if P[i][2] >= 0.0 or slipping[i]]
        if moved:
            old = context.get_discrete_state(self._anchor_index).CopyToVector()
            a = discrete_state.get_mutable_vector(self._anchor_index)
            for i in moved:
                p = P[i]
                if p[2] >= 0.0:  # airborne: the anchor follows the foot, ready for touchdown
                    a.SetAtIndex(3 * i, p[0])
                    a.SetAtIndex(3 * i + 1, p[1])
                else:  # slipping: the spring alone gives the capped force
                    fx, fy = sol.force[i][0], sol.force[i][1]
                    nx, ny = p[0] + fx / self._law.K_H, p[1] + fy / self._law.K_H
                    dx, dy = nx - old[3 * i], ny - old[3 * i + 1]
                    a.SetAtIndex(3 * i + 2, old[3 * i + 2] + (dx * dx + dy * dy) ** 0.5)
                    a.SetAtIndex(3 * i, nx)
                    a.SetAtIndex(3 * i + 1, ny)
        if self._stateful_mobility and round(value_of(context.get_time()) / self._h) % self._refresh == 0:
            discrete_state.get_mutable_vector(self._mobility_index).SetFromVector(
                self.CalcMobility(self._state_port.Eval(context)))
