"""ContactStateSum: one `contact_state` (contact_state.py's layout) of two soil systems that share the
feet, each serving its own soil family's regions of a ground map (SoilContactForce on the
spring-damper patches, BekkerSoilForce on the Bekker ones): the geometry (d, d_dot, p_WF) is the
same in both, the forces add (a foot stands in one family's soil at a time, the other's is zero).

Ports: inputs `contact_state_0`, `contact_state_1` (32 each); output `contact_state` (32).
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from locosoil.systems.soil.contact_state import CONTACT_STATE_FIELDS, CONTACT_STATE_SIZE, FIELDS_PER_FOOT

FORCE_ROWS = np.array([FIELDS_PER_FOOT * i + CONTACT_STATE_FIELDS.index(f) for i in range(CONTACT_STATE_SIZE // FIELDS_PER_FOOT)
                       for f in ("f_x", "f_y", "f_z")])


class ContactStateSum(LeafSystem):
    def __init__(self):
        super().__init__()
        self._a = self.DeclareVectorInputPort("contact_state_0", CONTACT_STATE_SIZE)
        self._b = self.DeclareVectorInputPort("contact_state_1", CONTACT_STATE_SIZE)
        self.DeclareVectorOutputPort("contact_state", CONTACT_STATE_SIZE, self._Calc)

    def _Calc(self, context, output: BasicVector):
        y = np.array(self._a.Eval(context))
        y[FORCE_ROWS] += self._b.Eval(context)[FORCE_ROWS]
        output.SetFromVector(y)
