"""3-D motion of ROTTO (thesis section 5.4): the robot's legs on a compliant ground with
position loops (:mod:`.robot`)."""

from walking.spatial.robot import LegGains, LegLoops, Rotto3D, stand

__all__ = ["LegGains", "LegLoops", "Rotto3D", "stand"]
