"""The layout of SoilContactForce's `contact_state` output, with named accessors.

Per foot, in LEG_NAMES order (front_left, front_right, rear_left, rear_right), eight values:
    d (m, penetration below z = 0), d_dot (m/s), f_x, f_y, f_z (N, world, the soil's force on
    the foot), p_x, p_y, p_z (m, p_WF_W: the foot point in world).
The accessors take a leg name and work on one sample (a vector of 32) and on a log (32 x N)
alike, so user code never needs the stride:

    cs = diagram.GetOutputPort("contact_state").Eval(context)
    penetration(cs, "front_left"), foot_force(cs, "rear_right"), foot_position(log.data(), leg)
"""

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES

CONTACT_STATE_FIELDS = ("d", "d_dot", "f_x", "f_y", "f_z", "p_x", "p_y", "p_z")
FIELDS_PER_FOOT = len(CONTACT_STATE_FIELDS)
CONTACT_STATE_SIZE = FIELDS_PER_FOOT * len(LEG_NAMES)


def contact_state_index(leg: str, field: str) -> int:
    """Row of `field` (one of CONTACT_STATE_FIELDS) of `leg` (one of LEG_NAMES)."""
    if leg not in LEG_NAMES:
        raise ValueError(f"leg = {leg!r} is unknown: allowed {', '.join(LEG_NAMES)}")
    if field not in CONTACT_STATE_FIELDS:
        raise ValueError(f"field = {field!r} is unknown: allowed {', '.join(CONTACT_STATE_FIELDS)}")
    return FIELDS_PER_FOOT * LEG_NAMES.index(leg) + CONTACT_STATE_FIELDS.index(field)


def contact_field(contact_state, leg: str, field: str) -> np.ndarray:
    """One field of one foot: a scalar of a sample, a row (N) of a log."""
    return np.asarray(contact_state)[contact_state_index(leg, field)]


def _rows(contact_state, leg: str, fields) -> np.ndarray:
    cs = np.asarray(contact_state)
    return cs[[contact_state_index(leg, f) for f in fields]]


def penetration(contact_state, leg: str) -> np.ndarray:
    """d (m): how far the foot is below the undisturbed surface (negative: above it)."""
    return contact_field(contact_state, leg, "d")


def foot_force(contact_state, leg: str) -> np.ndarray:
    """f_W (N, 3 or 3 x N): the soil's force on the foot, world frame."""
    return _rows(contact_state, leg, ("f_x", "f_y", "f_z"))


def foot_position(contact_state, leg: str) -> np.ndarray:
    """p_WF_W (m, 3 or 3 x N): the foot point in world."""
    return _rows(contact_state, leg, ("p_x", "p_y", "p_z"))


def contact_state_names() -> list:
    """Names of the 32 rows, "<leg>.<field>" (e.g. "front_left.f_z")."""
    return [f"{leg}.{f}" for leg in LEG_NAMES for f in CONTACT_STATE_FIELDS]
