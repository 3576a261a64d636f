"""What a library command refuses, and how (project issue 26, "Why"): a damaged file, a folder
given for a file, a scheduler address that is malformed or leads nowhere, a grid too large to
build, a target that cannot be built into. Each ends with one line on stderr, exit 3, no
traceback and no warning, and leaves no file behind (no lock, no journal, no output).

References: the library's own bytes (a byte flipped inside a gait's numbers must be found by
the checksum, since HDF5 checks none of them), the grid's bound
(:data:`ballistic.library.MAX_GRID_POINTS`), the scheduler's time budget
(:data:`ballistic.library.SCHEDULER_TIMEOUT_S`).
"""

from __future__ import annotations

import json
import os
import random
import shutil
import socket
import subprocess
import sys
import threading
import time
import tracemalloc
from collections.abc import Iterator
from pathlib import Path

import h5py
import pytest
from conftest import rotto_here

from ballistic import RunSettings, build_library, library_family, parse_grid
from ballistic.library import MAX_GRID_POINTS, SCHEDULER_TIMEOUT_S, LibraryError

#: interpreter-free slack of a refused scheduler over its budget [s] (the command's own
#: work: argument parsing, the robot's family, the grid)
SCHEDULER_SLACK_S = 2.0
#: byte offsets flipped at random in the whole file
RANDOM_FLIPS = 24
#: bytes flipped in each object's header, from its start [B]
HEADER_FLIPS = (6, 24, 48)


def _one_line_refusal(r: subprocess.CompletedProcess[str]) -> str:
    """The refusal's line, once checked: exit 3, one line, no traceback, no warning."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 3 and len(lines) == 1, (r.returncode, r.stderr)
    assert lines[0].startswith("rotto: error: ") and "Warning" not in r.stderr, r.stderr
    return lines[0]


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A library of two five-link gaits."""
    path = tmp_path_factory.mktemp("refusals") / "lib.h5"
    axes = parse_grid("step_length=0.2, T=0.45:0.5:2", library_family("five_link").parameters)
    build_library("five_link", axes, path, run=RunSettings(workers=1, progress=False))
    return path


def _flipped(src: Path, dst: Path, offset: int) -> Path:
    data = bytearray(src.read_bytes())
    data[offset] ^= 0xFF
    dst.write_bytes(bytes(data))
    return dst


def test_a_byte_flipped_in_a_gait_is_found_by_its_checksum(library: Path, tmp_path: Path) -> None:
    """Mutation caught: no checksum (the flipped number reads back as a valid gait: exit 0,
    and the export holds the wrong number)."""
    with h5py.File(library, "r") as f:
        name = next(k for k in f if k.startswith("gait_"))
        offset = f[name]["q"].id.get_offset()
    assert offset is not None
    damaged = _flipped(library, tmp_path / "damaged.h5", offset + 3)
    out = tmp_path / "out.npz"
    for command in (("info", str(damaged)), ("export", str(damaged), "-o", str(out))):
        line = _one_line_refusal(rotto_here("library", *command))
        assert f"{damaged} is damaged: its gait {name[5:]} does not match its checksum" in line
    assert not out.exists()


def test_any_byte_flipped_gives_a_library_or_one_line(library: Path, tmp_path: Path) -> None:
    """Bytes of every object's header (where HDF5 finds its members and attributes), and bytes
    at random. Mutation caught: the read errors of a damaged HDF5 file (h5py's OSError,
    KeyError, RuntimeError, a JSON or Unicode error) not turned into a LibraryError, in
    reading the index or in reading a gait back: a traceback."""
    headers: list[int] = []
    with h5py.File(library, "r") as f:
        f.visititems(lambda name, obj: headers.append(h5py.h5o.get_info(obj.id).addr))
    size = library.stat().st_size
    offsets = [a + k for a in headers for k in HEADER_FLIPS]
    offsets += random.Random(26).sample(range(size), RANDOM_FLIPS)
    refused = 0
    for offset in offsets:
        damaged = _flipped(library, tmp_path / f"flip_{offset}.h5", offset)
        out = tmp_path / f"flip_{offset}.csv"
        for command in (("info", str(damaged)), ("export", str(damaged), "-o", str(out))):
            r = rotto_here("library", *command)
            if r.returncode != 0:
                _one_line_refusal(r)
                refused += 1
        damaged.unlink()
    assert refused >= len(offsets)  # most of these bytes matter (and both commands see it)


def test_a_folder_is_said_to_be_a_folder(library: Path, tmp_path: Path) -> None:
    """Mutation caught: a folder called a missing file ("no such library file")."""
    for command in (
        ("library", "info", str(tmp_path)),
        ("library", "export", str(tmp_path), "-o", str(tmp_path / "x.csv")),
        ("library", "get", str(tmp_path), "--T", "0.45"),
        ("gait", "show", str(tmp_path)),
    ):
        line = _one_line_refusal(rotto_here(*command))
        assert f"{tmp_path} is a folder, not a" in line and "no such" not in line, line
    missing = tmp_path / "missing.h5"
    line = _one_line_refusal(rotto_here("library", "info", str(missing)))
    assert line.endswith(f"{missing}: no such library file")


@pytest.fixture
def silent_listener() -> Iterator[str]:
    """An address where a server accepts connections and never answers."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def accept() -> None:
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:  # closed
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for c in held:
        c.close()


@pytest.fixture
def http_server() -> Iterator[str]:
    """An address where a server answers every connection with an HTTP reply."""
    server = socket.create_server(("127.0.0.1", 0))

    def serve() -> None:
        while True:
            try:
                c = server.accept()[0]
            except OSError:
                return
            c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 64)
            c.close()

    threading.Thread(target=serve, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()


def _refused_port() -> str:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))  # bound, not listening: connections are refused
    port = s.getsockname()[1]
    s.close()
    return f"tcp://127.0.0.1:{port}"


def test_a_bad_scheduler_address_fails_fast_in_one_line(
    tmp_path: Path, silent_listener: str, http_server: str
) -> None:
    """Mutations caught: Dask's own connect (it retries a refused port for 30 s and waits on a
    silent one without end: over the budget), the address checked after the build's first
    line (stdout not empty), a lock or a file left behind."""
    out = tmp_path / "lib.h5"
    cases = [
        ("foo", "missing port number"),
        ("http://127.0.0.1:8786", "protocol 'http'"),
        ("tcp://127.0.0.1:99999", "outside 1..65535"),
        (_refused_port(), "Connection refused"),
        (silent_listener, "gives no answer within"),
        (http_server, "does not speak Dask's protocol"),
    ]
    for address, needle in cases:
        t0 = time.perf_counter()
        r = rotto_here(
            "library", "build", "five_link", "--grid", "T=0.45", "-o", str(out),
            "--scheduler", address,
        )  # fmt: skip
        elapsed = time.perf_counter() - t0
        line = _one_line_refusal(r)
        assert needle in line and r.stdout == "", (address, line, r.stdout)
        assert elapsed < SCHEDULER_TIMEOUT_S + SCHEDULER_SLACK_S, (address, elapsed)
        assert os.listdir(tmp_path) == [], address


def test_a_build_on_a_running_scheduler(tmp_path: Path) -> None:
    """The same check lets a real scheduler through. Mutation caught: a handshake that a
    Dask scheduler does not pass (the build refused)."""
    import logging

    from distributed import LocalCluster

    out = tmp_path / "lib.h5"
    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",  # (in one process, Dask's default is inproc://)
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.CRITICAL,
    ) as cluster:
        r = subprocess.run(
            [sys.executable, "-m", "walking.cli", "library", "build", "five_link", "--grid",
             "T=0.45:0.5:2", "-o", str(out), "--scheduler", cluster.scheduler_address,
             "--json", "--quiet"],
            capture_output=True, text=True, timeout=300, check=False,
        )  # fmt: skip
    assert r.returncode == 0 and "Warning" not in r.stderr, r.stderr
    assert json.loads(r.stdout)["statuses"] == {"converged": 2}
    assert sorted(os.listdir(tmp_path)) == ["lib.h5"]


def test_a_grid_too_large_is_refused_before_allocating(tmp_path: Path) -> None:
    """Mutations caught: the bound checked after ``np.linspace`` (8 GB for 1e9 values: over
    the allocation budget, or a MemoryError), the product of the axes not bounded."""
    allowed = library_family("five_link").parameters
    budget = 2**20  # [B]
    for text, needle in [
        ("step_length=0.1:0.4:1000000000", "n = 1000000000 is more than a library takes"),
        ("step_length=0.1:0.4:1000, T=0.3:0.6:1000", "1000 x 1000 = 1000000 points"),
        ("step_length=0.1:0.4:100, T=0.3:0.6:100, bending=0:0.1:100", "= 1000000 points"),
    ]:
        tracemalloc.start()
        try:
            with pytest.raises(LibraryError, match=needle):
                parse_grid(text, allowed)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < budget, (text, peak)
    limit = parse_grid(f"T=0.3:0.6:{MAX_GRID_POINTS}", allowed)  # the bound itself is taken
    assert limit[0].size == MAX_GRID_POINTS
    out = tmp_path / "lib.h5"
    r = rotto_here("library", "build", "five_link", "--grid", "T=0.3:0.6:1e9", "-o", str(out))
    _one_line_refusal(r)
    r = rotto_here(
        "library", "build", "five_link", "--grid", "T=0.3:0.6:1000000000", "-o", str(out)
    )
    assert f"({MAX_GRID_POINTS} grid points)" in _one_line_refusal(r) and r.stdout == ""
    assert os.listdir(tmp_path) == []


def test_a_refused_target_keeps_no_lock(library: Path, tmp_path: Path) -> None:
    """Mutations caught: the lock taken before the output is checked, or not removed when the
    build is refused inside it (another family's library); a lock that cannot be created
    raising a traceback."""
    lib = shutil.copy(library, tmp_path / "lib.h5")
    (tmp_path / "folder").mkdir()
    (tmp_path / "notes.txt").write_text("mine\n")
    before = sorted(os.listdir(tmp_path))
    for robot, target, needle in [
        ("five_link", tmp_path / "folder", "is a folder"),
        ("five_link", tmp_path / "notes.txt", "a file rotto does not know"),
        ("five_mass", lib, "cannot take gaits of five_mass"),
        ("five_link", tmp_path / "no" / "lib.h5", "does not exist"),
    ]:
        r = rotto_here("library", "build", robot, "--grid", "T=0.45", "-o", str(target))
        assert needle in _one_line_refusal(r)
        assert sorted(os.listdir(tmp_path)) == before and os.listdir(tmp_path / "folder") == []
    r = rotto_here("library", "build", "five_link", "--grid", "T=0.45", "-o", "/proc/lib.h5")
    assert "/proc" in _one_line_refusal(r)
