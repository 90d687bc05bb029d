"""The exceptions of vservo.

Every error raised by the package derives from :class:`Error`; each also
derives from the builtin that names its kind, so ``except ValueError`` and
``except FileNotFoundError`` work as usual.
"""


class Error(Exception):
    """The base of every vservo error (the message is the Rust error's)."""


class InvalidValueError(Error, ValueError):
    """A value outside its domain: a non-finite pose, an unknown scheme, a
    gain <= 0, a point behind the camera, a malformed scenario file..."""


class ShapeError(InvalidValueError):
    """An array of the wrong shape or dtype; the message names the expected
    dtype and shape and what was given."""


class NotFoundError(Error, FileNotFoundError):
    """A file (scenario, campaign, URDF) that does not exist."""
