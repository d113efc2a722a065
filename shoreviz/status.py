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
    HORIZON_ONLY = "horizon_only"  # no shoreline in view: pitch and roll from a sharp sea horizon, azimuth as given
    FAILED = "failed"

    @property
    def exit_code(self) -> int:
        """0 when a correction was computed, 4 when it was but is ambiguous, 3 otherwise (README, "Exit codes")."""
        if self == Status.AMBIGUOUS:
            return 4
        return 0 if self in (Status.OK, Status.DEGENERATE, Status.HORIZON_ONLY) else 3


@dataclass(frozen=True)
class Warning_:
    """A warning of a result: a stable ``code`` and a one-line ``message`` for people."""

    code: str
    message: str

    def as_dict(self) -> dict:
        """The JSON form."""
        return {"code": self.code, "message": self.message}
