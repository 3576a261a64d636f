"""The error types of rotto: one base class, one subclass per kind of bad input."""

from __future__ import annotations


class RottoError(Exception):
    """Base class of every error rotto raises on purpose."""


class UnknownModelError(RottoError, KeyError):
    """A model name that is neither a bundled model nor an existing URDF path."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class URDFError(RottoError):
    """A URDF file that cannot be parsed or describes an unusable tree."""


class DimensionError(RottoError, ValueError):
    """A configuration, velocity, acceleration or torque vector of the wrong size."""


class UnknownJointError(RottoError, KeyError):
    """A joint name (in a lock list, a DOF set, a mapping) that the model does not have."""

    def __str__(self) -> str:
        return str(self.args[0])


class ParameterError(RottoError, ValueError):
    """A parameter file entry that is missing, malformed or physically impossible."""


class ImpactError(RottoError):
    """An impact map that cannot be evaluated (no swing foot, singular contact)."""


class ViewerError(RottoError):
    """A motion that cannot be shown or exported (unknown file, bad frame rate, geometry)."""


class LogFileError(RottoError):
    """A simulation-log file that cannot be written or read back."""


class MirrorError(RottoError, ValueError):
    """A model whose mirror image is not defined (a joint off the principal axes, a joint
    or link with no left/right counterpart)."""


class OutputError(RottoError):
    """An output path that cannot be written, or holds a file that must not be replaced."""


class SpecError(ParameterError):
    """A robot description (spec) that is malformed, does not match its URDF, or asks for
    what the robot cannot have (a wrong foot frame, a mirror map that does not mirror)."""
