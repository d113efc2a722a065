"""Exception hierarchy.

Every error a user can cause derives from :class:`InputError`; the CLI turns it into a
one-line message and exit code 2. A run whose input was fine but that finds no answer
(no shoreline in view, ...) is not an error: its result's status says so (exit code 3).
:class:`OutputError` (exit code 5): an output could not be written (a full disk, a quota,
a read-only folder); :class:`FolderBusyError` (exit code 6): another run holds the output
folder. Each class's ``exit_code`` is the code the command line leaves with.
"""


class ShorevizError(Exception):
    """Base class of all shoreviz errors."""

    exit_code = 3


class InputError(ShorevizError, ValueError):
    """Bad input given by the user (exit code 2)."""

    exit_code = 2


class MetadataError(InputError):
    """A photo's metadata is missing or malformed."""


class PhotoError(InputError):
    """A photo cannot be read or decoded."""


class CameraError(InputError):
    """Camera calibration is missing or malformed."""


class ChartError(InputError):
    """A chart cannot be read or holds no usable shoreline."""


class OutputError(ShorevizError):
    """An output could not be written: the message names the folder, the file and why (exit code 5)."""

    exit_code = 5


class FolderBusyError(ShorevizError):
    """Another run holds the output folder's run lock; the message names it (exit code 6)."""

    exit_code = 6
