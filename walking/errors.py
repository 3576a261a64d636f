"""The one error of the controller layer."""

from __future__ import annotations

from rotto_dyn.errors import RottoError


class ControllerError(RottoError, ValueError):
    """Controller, actuator or set-point parameters that are physically impossible or
    inconsistent (``l_min >= l_max``, a negative gain or time constant, set-point times that
    do not increase), or a controller fed a non-finite state."""
