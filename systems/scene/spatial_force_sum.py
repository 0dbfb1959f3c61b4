"""SpatialForceSum: concatenates lists of ExternallyAppliedSpatialForce for the plant's single
`applied_spatial_force` input, treating an input that is neither connected nor fixed as empty.

Drake's ExternallyAppliedSpatialForceMultiplexer requires every input to have a value; the
station's exported `applied_spatial_force` (a user's extra disturbances) is optional, so it needs
this one. A TemplateSystem (float, AutoDiffXd): the station it sits in is linearized.

Ports: inputs `spatial_forces_0` ... `spatial_forces_{n-1}` (lists); output `spatial_forces`.
"""

from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("SpatialForceSum_", T_list=[float, AutoDiffXd])
def SpatialForceSum_(T):
    class Impl(LeafSystem_[T]):
        """Args: num_inputs (>= 1)."""

        def _construct(self, num_inputs: int, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._n = int(num_inputs)

            def model():
                return AbstractValue.Make([ExternallyAppliedSpatialForce_[T]()])

            self._inputs = [self.DeclareAbstractInputPort(f"spatial_forces_{i}", model()) for i in range(self._n)]
            self.DeclareAbstractOutputPort("spatial_forces", model, self._Calc,
                                           prerequisites_of_calc={self.all_input_ports_ticket()})

        def _Calc(self, context, output):
            forces = []
            for port in self._inputs:
                if port.HasValue(context):
                    forces += port.Eval(context)
            output.set_value(forces)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._n, converter=converter)

    return Impl


SpatialForceSum = SpatialForceSum_[None]  # the float instantiation
