"""Exception hierarchy.

Every error a user can cause derives from :class:`InputError`; the CLI turns it into a
one-line message and exit code 2. A run whose input was fine but that finds no answer
(no shoreline in view, ...) is not an error: its result's status says so (exit code 3).
"""


class ShorevizError(Exception):
    """Base class of all shoreviz errors."""


class InputError(ShorevizError, ValueError):
    """Bad input given by the user (exit code 2)."""


class MetadataError(InputError):
    """A photo's metadata is missing or malformed."""


class PhotoError(InputError):
    """A photo cannot be read or decoded."""


class CameraError(InputError):
    """Camera calibration is missing or malformed."""


class ChartError(InputError):
    """A chart cannot be read or holds no usable shoreline."""
