"""When a planning run stops: composable terminations, checked between generations and inside
long work (pymoo's ``core/termination.py``, ``TerminateIfAny``; nav2's ``cancel_checker``).

A :class:`Termination` answers :meth:`~Termination.reason` with a stop reason (one of the
``STOP_*`` constants of :mod:`.result`) or None to go on. The planner asks between
generations, and through a :class:`Checkpoint` between the operator stages of a generation
and inside every long loop of the seeding (map preprocessing included), so a time budget or a
cancel request stops a run within one stage instead of one generation or one seeding step.

Clocks are injectable (``clock=``): tests drive :class:`MaxTime` with a fake clock instead of
sleeping.
"""
from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence

from .result import STOP_CANCELLED, STOP_GENERATIONS, STOP_TIME_BUDGET

Clock = Callable[[], float]


class Termination(ABC):
    """Decides whether a run stops. Subclasses define :meth:`reason` and, if they measure
    something from the run's start, :meth:`start`."""

    def start(self) -> None:
        """Called once when the run begins (before any seeding)."""

    @abstractmethod
    def reason(self, generation: int) -> str | None:
        """The stop reason, or None to continue. ``generation``: generations completed."""

    def remaining(self) -> float:
        """Seconds left before this termination fires by itself (inf: no time limit)."""
        return math.inf


class MaxGenerations(Termination):
    """Stop once ``generations`` generations have completed (paper §4.1 step 5)."""

    def __init__(self, generations: int):
        self.generations = generations

    def reason(self, generation: int) -> str | None:
        return STOP_GENERATIONS if generation >= self.generations else None


class MaxTime(Termination):
    """Stop once ``seconds`` of wall time (``clock``) have passed since :meth:`start`;
    ``seconds`` <= 0 or inf means no limit.

    ``deadline``: an absolute ``clock`` time (seconds) to stop at instead, e.g. a request's
    arrival + budget, so time spent before the run counts; ``seconds`` is then ignored and
    inf means no limit. :meth:`remaining` is negative once it has passed.
    """

    def __init__(self, seconds: float = 0.0, clock: Clock = time.perf_counter, *,
                 deadline: float | None = None):
        self.seconds = seconds
        self.clock = clock
        self._fixed = deadline
        self.deadline = math.inf if deadline is None else deadline

    def start(self) -> None:
        if self._fixed is not None:
            self.deadline = self._fixed
        else:
            self.deadline = (self.clock() + self.seconds if 0 < self.seconds < math.inf
                             else math.inf)

    def reason(self, generation: int) -> str | None:
        if self.deadline == math.inf:
            return None
        return STOP_TIME_BUDGET if self.clock() >= self.deadline else None

    def remaining(self) -> float:
        return self.deadline - self.clock() if self.deadline < math.inf else math.inf


class Cancellation(Termination):
    """Stop when ``should_cancel()`` returns true (a node's cancel flag, Ctrl-C)."""

    def __init__(self, should_cancel: Callable[[], bool]):
        self.should_cancel = should_cancel

    def reason(self, generation: int) -> str | None:
        return STOP_CANCELLED if self.should_cancel() else None


class AnyOf(Termination):
    """Stop as soon as any part stops; the reason is the first part's that does, in order."""

    def __init__(self, parts: Sequence[Termination]):
        self.parts = tuple(parts)

    def start(self) -> None:
        for part in self.parts:
            part.start()

    def reason(self, generation: int) -> str | None:
        for part in self.parts:
            found = part.reason(generation)
            if found is not None:
                return found
        return None

    def remaining(self) -> float:
        return min((part.remaining() for part in self.parts), default=math.inf)


class Interrupted(Exception):
    """Raised by a :class:`Checkpoint` inside long work when the termination fires; the
    planner catches it and returns what it has. ``reason``: the stop reason."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class WouldOverrun(Interrupted):
    """Raised by :meth:`Checkpoint.reserve`: the next step would not finish within the time
    budget. The work that asked may be skipped (an optional seed) while the run goes on."""

    def __init__(self, needed: float, left: float):
        super().__init__(STOP_TIME_BUDGET)
        self.needed, self.left = needed, left


class Checkpoint:
    """A callable handed to long-running work (seeding, map preprocessing, operator stages):
    calling it raises :class:`Interrupted` when ``termination`` fires. Generations do not
    advance inside such work, so only time and cancel requests can fire there.

    Functions that take a ``checkpoint`` argument default to :func:`no_checkpoint`.
    """

    def __init__(self, termination: Termination, generation: Callable[[], int] = lambda: 0):
        self.termination = termination
        self.generation = generation

    def __call__(self) -> None:
        found = self.termination.reason(self.generation())
        if found is not None:
            raise Interrupted(found)

    def reserve(self, seconds: float) -> None:
        """Before a step that cannot be interrupted and is expected to take ``seconds`` (a
        large GEOS call): raise :class:`WouldOverrun` now if the time budget would run out
        during it, so that the budget holds instead of overrunning by the step."""
        self()
        if self.termination.remaining() < seconds:
            raise WouldOverrun(seconds, self.termination.remaining())


def default_termination(generations: int, max_planning_time: float = 0.0,
                        should_cancel: Callable[[], bool] | None = None,
                        clock: Clock = time.perf_counter, *,
                        deadline: float | None = None) -> AnyOf:
    """Generations, then cancellation, then the time budget: the order in which a run's stop
    reason is decided when several apply at once. ``deadline``: the budget as an absolute
    ``clock`` time instead of ``max_planning_time`` seconds from the start (see
    :class:`MaxTime`)."""
    parts: list[Termination] = [MaxGenerations(generations)]
    if should_cancel is not None:
        parts.append(Cancellation(should_cancel))
    parts.append(MaxTime(max_planning_time, clock, deadline=deadline))
    return AnyOf(parts)


#: The checkpoint of work run without a termination: never interrupts.
no_checkpoint = Checkpoint(AnyOf([]))


def polled_blocks(count: int, size: int, checkpoint: Checkpoint = no_checkpoint):
    """Slices of ``range(count)`` of ``size`` items, the checkpoint polled before each: a long
    vectorised query split so that a budget or a cancel is heard between its blocks (and the
    blocks already done are kept when it raises)."""
    for first in range(0, count, size):
        checkpoint()
        yield slice(first, first + size)
