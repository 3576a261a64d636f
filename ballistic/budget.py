"""A wall-clock budget shared by every stage of one solve.

``rotto ballistic solve --timeout S`` (``solve_step(settings=SolveSettings(timeout_s=S))``)
bounds the whole solve: IPOPT, the replays and the LM polish after it, the fallbacks of
``auto``, every solve of a continuation. One :class:`Budget` is made when the solve starts
and handed down, so that a stage started late gets only what is left, never a fresh budget
of its own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ballistic.errors import SolveTimeoutError


@dataclass(frozen=True)
class Budget:
    """``timeout_s`` [s] of wall-clock time from ``start`` (a ``time.perf_counter()`` value)."""

    timeout_s: float
    start: float = field(default_factory=time.perf_counter)

    @classmethod
    def of(cls, timeout_s: float, outer: Budget | None = None) -> Budget:
        """A budget of ``timeout_s`` from now, or ``outer`` when that ends first."""
        now = time.perf_counter()
        if outer is not None and outer.deadline <= now + timeout_s:
            return outer
        return cls(timeout_s, now)

    @property
    def deadline(self) -> float:
        """The ``time.perf_counter()`` value at which the budget is spent."""
        return self.start + self.timeout_s

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.start

    def left(self) -> float:
        """Seconds left (0 once spent)."""
        return max(0.0, self.deadline - time.perf_counter())

    @property
    def spent(self) -> bool:
        return time.perf_counter() >= self.deadline

    def message(self, where: str = "") -> str:
        """``time budget of 5 s spent (after 5.01 s[, where])``."""
        return f"time budget of {self.timeout_s:g} s spent (after {self.elapsed():.3g} s" + (
            f", {where})" if where else ")"
        )

    def check(self, where: str = "") -> None:
        """Raise :class:`SolveTimeoutError` once the budget is spent."""
        if self.spent:
            raise SolveTimeoutError(self.message(where))
