"""A library written for tools outside rotto: CSV, NumPy ``.npz``, MATLAB ``.mat``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ballistic.errors import LibraryError
from ballistic.library.entry import INDEX_FIELDS
from ballistic.library.store import _stored_gait, verify_library
from rotto_dyn.files import atomic

#: export formats: CSV (the index), NumPy .npz and MATLAB .mat (the index and every gait)
EXPORT_FORMATS: tuple[str, ...] = ("csv", "npz", "mat")


def export(path: str | Path, out: str | Path, fmt: str | None = None) -> int:
    """Write a library for tools outside rotto; returns the number of gaits written.

    ``csv``: the index, one row per grid point (columns: ``key``, the grid parameters, then
    :data:`INDEX_FIELDS`). ``npz`` / ``mat``: the index columns as arrays
    (``index_<column>``) and, for every converged gait, its samples ``t`` [s], ``q``
    [rad], ``v`` [rad/s] (rows in time), ``joint_names`` and its grid point, as
    ``g_<key>_<field>`` arrays (``.npz``) or one struct ``g_<key>`` each (``.mat``). The
    format is taken from ``out``'s extension unless given. The file is written atomically.

    Raises:
        LibraryError: an unknown format, not a library, or a damaged one
            (:func:`verify_library`: nothing is exported from it).
    """
    out = Path(out)
    fmt = (fmt or out.suffix.lstrip(".")).lower()
    if fmt not in EXPORT_FORMATS:
        raise LibraryError(f"unknown export format {fmt!r}; use one of {list(EXPORT_FORMATS)}")
    info = verify_library(path)
    columns = ["key", *info.parameters, *INDEX_FIELDS]
    rows = info.rows
    if fmt == "csv":
        _write_csv(out, columns, rows)
        return 0
    arrays = _index_arrays(columns, rows)
    gaits = 0
    for r in rows:
        if r["status"] != "converged":
            continue
        fields = _gait_fields(Path(path), r, list(info.parameters))
        if fmt == "npz":
            arrays |= {f"g_{r['key']}_{k}": v for k, v in fields.items()}
        else:
            arrays[f"g_{r['key']}"] = fields
        gaits += 1
    _write_arrays(out, fmt, arrays)
    return gaits


def _write_csv(out: Path, columns: list[str], rows: list[dict[str, Any]]) -> None:
    """The index as CSV, one row per grid point."""
    import csv

    with atomic(out) as tmp:
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)


def _index_arrays(columns: list[str], rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The index columns as arrays ``index_<column>`` (the key and status as strings)."""
    arrays: dict[str, Any] = {
        f"index_{c}": np.array(
            [r.get(c) for r in rows], dtype=object if c in ("key", "status") else float
        )
        for c in columns
    }
    arrays["index_key"] = np.array([r["key"] for r in rows], dtype="U20")
    arrays["index_status"] = np.array([r["status"] for r in rows], dtype="U16")
    return arrays


def _gait_fields(path: Path, row: dict[str, Any], parameters: list[str]) -> dict[str, Any]:
    """The arrays of the stored gait of an index row: samples, joint names, grid point."""
    g = _stored_gait(path, row["key"])
    return {
        "t": np.asarray(g.t),
        "q": np.asarray(g.q),
        "v": np.asarray(g.v),
        "joint_names": np.array(g.joint_names, dtype="U64"),
        "point": np.array([float(row[k]) for k in parameters]),
        "point_names": np.array(parameters, dtype="U32"),
    }


def _write_arrays(out: Path, fmt: str, arrays: dict[str, Any]) -> None:
    """``arrays`` written atomically as ``.npz`` or ``.mat``."""
    with atomic(out) as tmp:
        if fmt == "npz":
            with tmp.open("wb") as f:
                np.savez_compressed(f, **arrays)
        else:
            from scipy.io import savemat

            savemat(str(tmp), arrays, do_compression=True, appendmat=False)
