"""A normal (not editable) install works: the wheel carries the URDFs and the parameter file.

The wheel is built from this tree and installed with ``--no-deps`` into a fresh virtual
environment; the dependencies come from the test interpreter's site-packages through a
``.pth`` line (so no download, and this tree's editable install is not seen: a path added
by a ``.pth`` line is not scanned for ``.pth`` files of its own). The commands then run from
a folder outside the repository.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(ROOT),
            "--no-deps",
            "-w",
            str(dist),
            "-q",
        ],
        capture_output=True,
        text=True,
        cwd=tmp,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = dist.glob("rotto-*.whl")
    env = tmp / "env"
    venv.create(env, with_pip=False)
    site = next((env / "lib").glob("python*/site-packages"))
    deps = Path(sysconfig.get_paths()["purelib"])
    # the path first, then the dependencies' own start-up hooks (pinocchio's wheel finds
    # its modules through one), but not the editable install of this tree
    hooks = [
        line
        for pth in sorted(deps.glob("*.pth"))
        if not pth.name.startswith("__editable__")
        for line in pth.read_text().splitlines()
        if line.startswith("import ")
    ]
    (site / "_rotto_test_deps.pth").write_text("\n".join([str(deps), *hooks]) + "\n")
    inst = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(env / "bin" / "python"),
            "install",
            "--no-deps",
            "-q",
            str(wheel),
        ],
        capture_output=True,
        text=True,
        cwd=tmp,
    )
    if inst.returncode != 0:  # pip before 22.3 has no --python: install with the env's own
        inst = subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "install",
                "--no-deps",
                "-q",
                "--target",
                str(site),
                str(wheel),
            ],
            capture_output=True,
            text=True,
            cwd=tmp,
        )
    assert inst.returncode == 0, inst.stderr
    return env


def _run(env: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ROTTO_URDF_DIR")}
    return subprocess.run(
        [str(env / "bin" / "rotto"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=clean,
        timeout=300,
    )


def test_the_installed_package_is_the_wheel_not_this_tree(installed: Path, tmp_path: Path) -> None:
    code = "import rotto_dyn, rotto_dyn.params as p; print(rotto_dyn.__file__); print(p.urdf_dir())"
    r = subprocess.run(
        [str(installed / "bin" / "python"), "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    module, urdf = r.stdout.split()
    assert not Path(module).is_relative_to(ROOT), module
    assert Path(urdf).is_relative_to(installed) and (Path(urdf) / "rotto.urdf").is_file()


def test_models_check_and_a_five_link_solve_run_from_outside(
    installed: Path, tmp_path: Path
) -> None:
    r = _run(installed, "models", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = {row["name"] for row in json.loads(r.stdout)}
    assert {"rotto", "five_link", "frontal"} <= names
    r = _run(installed, "check", "--states", "3", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "FAIL" not in r.stdout
    r = _run(
        installed,
        "ballistic",
        "solve",
        "--model",
        "five_link",
        "--T",
        "0.5",
        "--absolute",
        "--q0",
        "0 -12 12 -12 12",
        "-o",
        "step.h5",
        "--json",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["converged"]
    assert (tmp_path / "step.h5").is_file()
