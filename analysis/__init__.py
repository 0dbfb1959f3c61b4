"""locosoil.analysis: pure functions of systems, contexts and logs; handed a built diagram or a log,
it never builds one. Rooms: `outcome` (metrics of logs), `dynamics` (linearization, modes),
`reports` (tables) and `figures` (plots), the last two above the first two. The modal analysis
is here too: `from locosoil.analysis import Modes, VelocityStates`.
"""

from locosoil.analysis.dynamics.stability import Modes, VelocityStates

__all__ = ["Modes", "VelocityStates"]
