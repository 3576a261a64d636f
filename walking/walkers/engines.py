"""Engines that run a walker (:class:`walking.walkers.walker.Walker`): rotto's hybrid integrator.

:class:`RottoEngine` runs any walker on :func:`rotto_dyn.hybrid.simulate`, in pieces ending
every :data:`CHUNK` seconds and at each push: a push is the walker's velocity change at the
start of the piece that begins at its instant, logged as an event ``push<k>``; a walk
interrupted (Ctrl-C, SIGTERM) keeps the pieces it finished, and goes on from the end of
the last one (:class:`WalkInterrupted`), sample for sample as if never stopped. MuJoCo's
engine, for ROTTO in 3-D, is :class:`walking.walkers.spatial.mujoco_engine.MujocoEngine`;
:func:`engine` names them both.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import replace
from typing import Any, cast

import numpy as np

from rotto_dyn.hybrid import Event, SimLog, SimulationSettings, simulate
from walking.walkers.walker import Engine, Push, Walker, WalkError, WalkStart, check_walk

#: a walk is simulated in pieces of this many seconds: where it can resume from [s]
CHUNK = 1.0


class WalkInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during a walk: ``log`` holds the pieces walked to the end (every
    :data:`CHUNK` seconds and at each push), from which a walk resumes; None if not one
    piece was done; ``interrupt`` the KeyboardInterrupt it stands for (a command line's
    SIGTERM is a subclass of its own, and says so in its exit code)."""

    def __init__(
        self,
        log: SimLog | None,
        interrupt: KeyboardInterrupt | None = None,
        t: float | None = None,
    ) -> None:
        super().__init__()
        self.log = log
        self.interrupt = interrupt if interrupt is not None else self
        self.t = float(log.t[-1]) if t is None and log is not None else t
        """the time walked to the end of the last piece [s] (None: not one piece)"""


def piece_ends(duration: float, pushes: Sequence[Push]) -> list[float]:
    """Where the pieces of a walk of ``duration`` [s] end: every :data:`CHUNK` seconds and
    at each push."""
    return sorted({*(p.t for p in pushes), *np.arange(CHUNK, duration, CHUNK).tolist(), duration})


def resumable(log: SimLog, duration: float, pushes: Sequence[Push]) -> float:
    """The time [s] an interrupted walk's ``log`` goes on from: the end of one of the walk's
    pieces, reached as the simulation went.

    Raises:
        WalkError: it ends elsewhere, or not as a completed piece does.
    """
    t0 = float(log.t[-1])
    if t0 not in piece_ends(duration, pushes) or log.status != "completed" or t0 >= duration:
        raise WalkError(
            f"the walk to resume ends at t = {t0:g} s ({log.status}), not at the end "
            f"of a piece of this walk (every {CHUNK:g} s and at each push)"
        )
    return t0


def resume_point(
    last: SimLog | None, duration: float, pushes: Sequence[Push]
) -> tuple[float, WalkStart]:
    """Where an interrupted walk whose last piece is ``last`` goes on: the time [s]
    (:func:`resumable`) and the state.

    Raises:
        WalkError: no samples to go on from, or not the end of a piece of this walk.
    """
    if last is None or not last.t.size:
        raise WalkError("the walk to resume has no samples")
    t0 = resumable(last, duration, pushes)
    return t0, WalkStart(last.mode[-1], last.q[-1], last.v[-1], last.z[-1])


def join_pieces(logs: Sequence[SimLog], kicks: Collection[float] = ()) -> SimLog:
    """One log of consecutive pieces; a piece's first sample repeats the last one of the
    piece before, and is dropped unless a push (at one of ``kicks`` [s]) changed the
    velocity there. Status, message and extras of the last piece; the bodies of all."""
    if len(logs) == 1:
        return logs[0]
    keep = [np.ones(logs[0].t.size, bool)]
    for lg in logs[1:]:
        k = np.ones(lg.t.size, bool)
        if lg.t.size and float(lg.t[0]) not in kicks:
            k[0] = False
        keep.append(k)
    pairs = list(zip(logs, keep, strict=True))
    last = logs[-1]
    return replace(
        last,
        t=np.concatenate([lg.t[k] for lg, k in pairs]),
        q=np.vstack([lg.q[k] for lg, k in pairs]),
        v=np.vstack([lg.v[k] for lg, k in pairs]),
        tau=np.vstack([lg.tau[k] for lg, k in pairs]),
        z=np.vstack([lg.z[k] for lg, k in pairs]),
        energy=np.concatenate([lg.energy[k] for lg, k in pairs]),
        mode=[m for lg, k in pairs for m, kk in zip(lg.mode, k, strict=True) if kk],
        events=[e for lg in logs for e in lg.events],
        wall_s=sum(lg.wall_s for lg in logs),
        rhs_evals=sum(lg.rhs_evals for lg in logs),
        extras=dict(last.extras),
        bodies={name: b for lg in logs for name, b in lg.bodies.items()} or last.bodies,
    )


class RottoEngine:
    """Rotto's hybrid integrator (:func:`rotto_dyn.hybrid.simulate`) running a walker in
    pieces (module docstring); ``settings``: the integrator's, in place of the walker's."""

    name = "rotto"

    def __init__(self, settings: SimulationSettings | None = None) -> None:
        self.settings = settings

    def pieces(
        self,
        walker: Walker,
        duration: float,
        pushes: Sequence[Push] = (),
        t0: float = 0.0,
        start: WalkStart | None = None,
    ) -> Iterator[SimLog]:
        """The walk's pieces from ``start`` (default the walker's) at ``t0`` (0, or the end
        of a piece of this walk: :func:`piece_ends`; a push there is given first) to
        ``duration`` [s], each simulated in turn, until one does not complete."""
        s = self.settings or walker.settings()
        st = start or walker.start()
        mode, q, v, z = st.mode, st.q, st.v, st.z
        kicks = {p.t: (k, p) for k, p in enumerate(pushes)}
        pending: Event | None = None
        if t0 in kicks:
            v, pending = self._push(walker, q, v, mode, *kicks[t0])
        for t_end in (c for c in piece_ends(duration, pushes) if c > t0):
            walker.before_piece(t0, mode, z)
            log = simulate(walker.modes, mode, q, v, t_end, z, s, t0=t0)
            if pending is not None:  # the energy after the push: the piece's first sample's
                after = float(log.energy[0]) if log.energy.size else pending.energy_before
                before = after if np.isnan(pending.energy_before) else pending.energy_before
                pushed = replace(pending, energy_before=before, energy_after=after)
                log = replace(log, events=[pushed, *log.events])
                pending = None
            yield log
            if log.status != "completed" or t_end >= duration:
                return
            q, v, z, mode = log.q[-1], log.v[-1], log.z[-1], log.mode[-1]
            if t_end in kicks:
                v, pending = self._push(walker, q, v, mode, *kicks[t_end], energy=log.energy[-1])
            t0 = t_end

    @staticmethod
    def _push(
        walker: Walker,
        q: Any,
        v: Any,
        mode: str,
        k: int,
        push: Push,
        energy: float = float("nan"),
    ) -> tuple[Any, Event]:
        after = walker.push_velocity(q, v, push, mode)
        return after, Event(push.t, f"push{k}", mode, mode, float(energy), float("nan"))

    def run(
        self,
        walker: Walker,
        duration: float,
        pushes: Sequence[Push] = (),
        progress: Callable[[float], None] | None = None,
        resume: SimLog | Iterable[SimLog] | None = None,
    ) -> SimLog:
        """The walk from standing (or from the end of ``resume``, an interrupted walk of the
        same request) to ``duration`` [s], its pieces joined; ``progress(t)`` after each.

        Raises:
            WalkError: a bad duration or push (:func:`~walking.walkers.walker.check_walk`), or a
                ``resume`` that is not an interrupted walk of this request.
            WalkInterrupted: Ctrl-C or SIGTERM, with the pieces walked so far.
        """
        check_walk(duration, pushes, walker.mass)
        kicks = {p.t for p in pushes}
        logs: list[SimLog] = []
        t0, start = 0.0, None
        if resume is not None:
            logs = [resume] if isinstance(resume, SimLog) else list(resume)
            t0, start = resume_point(logs[-1] if logs else None, duration, pushes)
            if progress is not None:
                progress(t0)
        try:
            for log in self.pieces(walker, duration, pushes, t0, start):
                logs.append(log)
                if progress is not None:
                    progress(float(log.t[-1]))
        except KeyboardInterrupt as stop:
            raise WalkInterrupted(join_pieces(logs, kicks) if logs else None, stop) from None
        log = join_pieces(logs, kicks)
        if log.status == "completed":
            log = replace(log, message=f"reached t = {duration:g} s")
        return log


#: the engines by name: a factory of each, given the walker it is to run, or where to find
#: it ("module:attribute", imported on first use: MuJoCo is an optional dependency)
_ENGINES: dict[str, Callable[[Walker], Engine] | str] = {
    "rotto": lambda walker: RottoEngine(),
    "mujoco": "walking.walkers.spatial.mujoco_engine:MujocoEngine.for_walker",
}


def _factory(name: str) -> Callable[[Walker], Engine]:
    found = _ENGINES[name]
    if isinstance(found, str):
        module, _, path = found.partition(":")
        obj: Any = importlib.import_module(module)
        for attr in path.split("."):
            obj = getattr(obj, attr)
        _ENGINES[name] = found = cast(Callable[[Walker], Engine], obj)
    return found


def register_engine(name: str, factory: Callable[[Walker], Engine]) -> None:
    """Make ``engine(name, walker)`` give ``factory(walker)``: how a new engine joins.

    Raises:
        WalkError: ``name`` is taken.
    """
    if name in _ENGINES:
        raise WalkError(f"an engine named {name!r} is registered already")
    _ENGINES[name] = factory


def engine_names() -> tuple[str, ...]:
    """The registered engines' names."""
    return tuple(_ENGINES)


def engine(name: str, walker: Walker) -> Engine:
    """The engine ``name`` (:func:`engine_names`) for ``walker``.

    Raises:
        WalkError: an unknown engine, or one that cannot run this walker (MuJoCo's
            :class:`~walking.walkers.spatial.mujoco_model.MujocoEngineError`, a ControllerError).
    """
    if name not in _ENGINES:
        raise WalkError(f"unknown engine {name!r}; choose one of: {', '.join(_ENGINES)}")
    return _factory(name)(walker)
