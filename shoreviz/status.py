"""Status of a result, and the warnings that explain it."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Status(StrEnum):
    """What a result means (docs/contracts.md, "Statuses and exit codes"): ok and degenerate give a correction."""

    OK = "ok"
    DEGENERATE = "degenerate"
    AMBIGUOUS = "ambiguous"  # a correction, but a second answer fits almost as well (shoreviz/matcher/trust.py)
    NO_SHORELINE = "no_shoreline"
    # no shoreline in view (or none matched): tilt and swing from a sharp sea horizon, azimuth as given
    HORIZON_ONLY = "horizon_only"
    FAILED = "failed"

    @property
    def exit_code(self) -> int:
        """The process exit code of every command (:data:`EXIT_CODES`)."""
        return EXIT_CODES[self]

    @property
    def answered(self) -> bool:
        """Whether the result carries an answer (ok, degenerate and ambiguous do)."""
        return self in (Status.OK, Status.DEGENERATE, Status.AMBIGUOUS)


#: The exit code of each status, the same for every command (``correct``, ``locate``, the demos; ``batch`` counts
#: the statuses in its summary and exits 0 when it ran through):
#: 0 an answer (ok; degenerate, flagged in its warnings; horizon_only: pitch and roll from the sea horizon),
#: 4 an answer that is ambiguous, 3 no answer.
#: Bad input and failures to write exit with their error's code (:mod:`shoreviz.errors`), before any status exists.
EXIT_CODES: dict[Status, int] = {Status.OK: 0, Status.DEGENERATE: 0, Status.HORIZON_ONLY: 0, Status.AMBIGUOUS: 4,
                                 Status.NO_SHORELINE: 3, Status.FAILED: 3}


@dataclass(frozen=True)
class Warning_:
    """A warning of a result: a stable ``code`` and a one-line ``message`` for people."""

    code: str
    message: str

    def as_dict(self) -> dict:
        """The JSON form."""
        return {"code": self.code, "message": self.message}
