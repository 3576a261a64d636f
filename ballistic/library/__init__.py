"""Gait libraries: families of ballistic steps over a grid (project issue 12).

A *family* (:class:`Family`) turns a grid point (step length, step time, body bending)
into a :class:`~ballistic.problem.StepProblem`; a *library* is an HDF5 file of the family's
gaits over a grid, with an index table (:data:`INDEX_FIELDS`) readable without loading any
trajectory.

**Build** (:func:`build`): the grid is cut into chains along the step-time axis (``T``, else
the last axis), one chain per value of the other axes. Each point is one task on a Dask
``distributed`` cluster (a ``LocalCluster`` by default, any scheduler by address): the first
point of a chain is solved cold (:func:`ballistic.solve.solve_step`, strategy ``auto``),
each next one warm, by Levenberg-Marquardt from its neighbour's states at the shooting
nodes moved to the new boundaries (:func:`warm_start`), through midpoints if that fails
(:data:`WARM_HALVINGS`), then by pseudo-arclength continuation from the neighbour (which
reports a fold when the branch turns back). Each gait is sampled segment by segment from its
shooting nodes (:attr:`ballistic.gait.Gait.restarts`), not by one shot from ``v(0)``.
The client submits a chain's next point only when the previous result has come back, with
the seed as a plain value: no task depends on another's future, so a worker that dies
loses only the task it was running (Dask runs it again) and never makes finished ones run
again. A failure (not converged, a fold, a blow-up of the integration)
is recorded with its reason; the chain goes on from a cold start.

**Storage that loses nothing**: only the client writes. Each finished point is committed
at once to a journal folder beside the library (``.<name>.journal/``), one small file per
point written to a temporary name and renamed (:func:`rotto_dyn.files.atomic`): a crash
leaves either the whole point or nothing. Every :attr:`BuildSettings.checkpoint_s` seconds
and at the end the journal is merged into the library, which is rewritten as a new file and
renamed over the old one, so the library file is always complete and readable. A rerun of
the same build reads the library and the journal, skips every point already stored under
its key (:func:`gait_key`: the model's parameter hash, the family, the grid point and the
solver settings) and seeds each chain from its last stored point. A lock file
(``<name>.lock``, ``fcntl.flock``) refuses a second build into the same library while one
runs; the operating system releases it when its holder dies, even by ``kill -9``.
An interrupt (Ctrl-C, or a SIGTERM the caller turns into one) merges what was committed and
raises :class:`BuildInterrupted` with the count; the workers never take the Ctrl-C
(:func:`_stop_signals_held`). The root and every gait group carry a SHA-256 of their
content (:data:`DIGEST`), checked on reading: a damaged file is refused, never read as
other numbers. A grid is bounded (:data:`MAX_GRID_POINTS`) before any value is made, and a
scheduler given by address must answer within :data:`SCHEDULER_TIMEOUT_S`.

**Queries** (:class:`Library`): the index is read once, so a lookup is an array search; a
query solves the step at the exact point from the blended gaits of the grid cell around it
(or the nearest one), or, with ``interpolate``, returns that blend without solving.

The package's modules: :mod:`~ballistic.library.grid` (axes, chains),
:mod:`~ballistic.library.settings`, :mod:`~ballistic.library.families` (families, gait keys),
:mod:`~ballistic.library.states` (a gait's states moved to a neighbouring point),
:mod:`~ballistic.library.entry` (a point's outcome, its index row),
:mod:`~ballistic.library.point` (solving one point), :mod:`~ballistic.library.store`
(reading a library file, checksums), :mod:`~ballistic.library.journal` (the build lock, the
journal, the merge), :mod:`~ballistic.library.cluster` (Dask), :mod:`~ballistic.library.builder`,
:mod:`~ballistic.library.queries`, :mod:`~ballistic.library.exports`.
"""

from __future__ import annotations

from ballistic.errors import LibraryError
from ballistic.library.builder import BuildInterrupted, BuildReport, build
from ballistic.library.cluster import CLIENT_TIMEOUT_S, SCHEDULER_TIMEOUT_S, check_scheduler
from ballistic.library.entry import INDEX_FIELDS, Entry
from ballistic.library.exports import EXPORT_FORMATS, export
from ballistic.library.families import (
    FAMILIES,
    Family,
    FamilyRef,
    PlanarLegFamily,
    RobotFamily,
    RottoSagittalFamily,
    cold_solve,
    family,
    family_of,
    gait_key,
)
from ballistic.library.grid import MAX_GRID_POINTS, Axis, chains, parse_grid
from ballistic.library.journal import (
    build_lock,
    commit,
    journal_dir,
    lock_path,
    merge,
    stored_rows,
)
from ballistic.library.point import WARM_HALVINGS, WARM_MAX_NFEV, solve_point
from ballistic.library.queries import Library, Query, query
from ballistic.library.settings import BuildSettings, RunSettings
from ballistic.library.states import move_states, node_states, states_at, warm_start
from ballistic.library.store import (
    DIGEST,
    LIBRARY_FORMAT,
    LIBRARY_VERSION,
    LibraryInfo,
    load_gait,
    read_library,
    verify_library,
)

__all__ = [
    "Axis",
    "BuildInterrupted",
    "BuildReport",
    "BuildSettings",
    "CLIENT_TIMEOUT_S",
    "DIGEST",
    "EXPORT_FORMATS",
    "Entry",
    "FAMILIES",
    "Family",
    "FamilyRef",
    "INDEX_FIELDS",
    "LIBRARY_FORMAT",
    "LIBRARY_VERSION",
    "Library",
    "LibraryError",
    "LibraryInfo",
    "MAX_GRID_POINTS",
    "PlanarLegFamily",
    "Query",
    "RobotFamily",
    "RottoSagittalFamily",
    "RunSettings",
    "SCHEDULER_TIMEOUT_S",
    "WARM_HALVINGS",
    "WARM_MAX_NFEV",
    "build",
    "build_lock",
    "chains",
    "check_scheduler",
    "cold_solve",
    "commit",
    "export",
    "family",
    "family_of",
    "gait_key",
    "journal_dir",
    "load_gait",
    "lock_path",
    "merge",
    "move_states",
    "node_states",
    "parse_grid",
    "query",
    "read_library",
    "solve_point",
    "states_at",
    "stored_rows",
    "verify_library",
    "warm_start",
]
