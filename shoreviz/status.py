"""Status of a result, and the warnings that explain it."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Status(StrEnum):
    """What a result means (README, exit codes): ``ok`` and ``degenerate`` give a correction."""

    OK = "ok"
    DEGENERATE = "degenerate"
    NO_SHORELINE = "no_shoreline"
    FAILED = "failed"

    @property
    def exit_code(self) -> int:
        """0 when a correction was computed, 3 otherwise (README, "Exit codes")."""
        return 0 if self in (Status.OK, Status.DEGENERATE) else 3


@dataclass(frozen=True)
class Warning_:
    """A warning of a result: a stable ``code`` and a one-line ``message`` for people."""

    code: str
    message: str

    def as_dict(self) -> dict:
        """The JSON form."""
        return {"code": self.code, "message": self.message}
