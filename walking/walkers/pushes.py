"""What a push may be: an impulse that a walker could meet outside a crash.

A push of ``J`` [N s] on a robot of mass ``m`` [kg] changes the velocity of its centre of
mass by ``J / m`` whatever the posture (the ground's reaction over the push's instant left
out). Beyond :data:`MAX_PUSH_SPEED` that is a collision, not a disturbance of walking: the
rigid-body impulse model stops being a description of it (the joints and the ground would
not hold), and the integrator is handed a state no walk comes from. Such a request is
refused before any simulation.
"""

from __future__ import annotations

import math

#: the largest change of the centre of mass's speed a push may cause [m/s] (a person
#: sprints at about 10 m/s; a walking robot shoved at half that has been hit, not pushed)
MAX_PUSH_SPEED = 5.0


def push_problem(impulse: float, mass: float) -> str | None:
    """Why a push of ``impulse`` [N s] on a robot of ``mass`` [kg] is not a push, or None."""
    if not math.isfinite(impulse):
        return f"push of {impulse} N s: the impulse must be finite"
    dv = abs(impulse) / mass
    if dv > MAX_PUSH_SPEED:
        return (
            f"push of {impulse:g} N s on {mass:.3g} kg changes the speed of the centre of mass "
            f"by {dv:.3g} m/s, more than {MAX_PUSH_SPEED:g} m/s: a collision, not a push "
            f"(at most {MAX_PUSH_SPEED * mass:.3g} N s on this robot)"
        )
    return None
