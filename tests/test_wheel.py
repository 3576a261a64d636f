"""A normal (not editable) install works: the wheel carries every package, the URDFs and the
parameter file.

The wheel is built from a copy of this tree and installed with ``--no-deps`` into a fresh virtual
environment; the dependencies come from the test interpreter's site-packages through a
``.pth`` line (so no download, and this tree's editable install is not seen: a path added
by a ``.pth`` line is not scanned for ``.pth`` files of its own). The commands then run from
a folder outside the repository.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path, PurePosixPath

import pytest

ROOT = Path(__file__).resolve().parent.parent


#: the folders whose every sub-folder holding Python files must ship as a package
PACKAGE_ROOTS = ("rotto_dyn", "ballistic", "walking")
#: the package that the repository's top-level urdf/ ships as (pyproject.toml's package-dir)
URDF_PACKAGE = "rotto_dyn/urdf"


@pytest.fixture(scope="module")
def source(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of this tree as git sees it (tracked and untracked files, not the ignored ones).

    The wheel is built from the copy because a build in place reuses ``build/lib``, and a
    package left there by an earlier build lands in the wheel even when pyproject.toml no
    longer lists it: the test would pass on the machine that hides the bug.
    """
    dest = tmp_path_factory.mktemp("source")
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    )
    for name in filter(None, listed.stdout.split("\0")):
        if (ROOT / name).is_file():  # a tracked file deleted from the work tree is listed too
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    return dest


@pytest.fixture(scope="module")
def wheel(source: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    dist = tmp_path_factory.mktemp("dist")
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(source),
            "--no-deps",
            "-w",
            str(dist),
            "-q",
        ],
        capture_output=True,
        text=True,
        cwd=dist,
    )
    assert build.returncode == 0, build.stderr
    (built,) = dist.glob("rotto-*.whl")
    return built


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("installed")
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


def test_the_wheel_carries_every_package_and_only_the_package_data(
    source: Path, wheel: Path
) -> None:
    with zipfile.ZipFile(wheel) as archive:
        names = {n for n in archive.namelist() if ".dist-info/" not in n}
    shipped = {str(PurePosixPath(n).parent) for n in names if n.endswith(".py")}
    in_tree = {
        path.parent.relative_to(source).as_posix()
        for root in PACKAGE_ROOTS
        for path in (source / root).rglob("*.py")
    }
    assert in_tree - shipped == set(), "add them to pyproject.toml's [tool.setuptools] packages"
    assert shipped == in_tree | {URDF_PACKAGE}
    assert {f"{URDF_PACKAGE}/rotto.urdf", f"{URDF_PACKAGE}/parameters.toml"} <= names
    robot_files = {
        f"{URDF_PACKAGE}/{path.name}"
        for path in (source / "urdf").iterdir()
        if path.suffix in (".urdf", ".toml")
    }
    data = {n for n in names if not n.endswith(".py")}
    assert data == robot_files | {f"{root}/py.typed" for root in PACKAGE_ROOTS}


def test_the_demo_runs_from_outside(installed: Path, tmp_path: Path) -> None:
    out = tmp_path / "demo"
    r = _run(installed, "demo", "-o", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr  # exit 1 when the DOF ladder stops
    assert (out / "five_link.h5").is_file()
    assert list((out / "ladder").glob("*.h5"))
    assert (out / "rotto_gait.html").stat().st_size > 0


def test_rotto_walks_in_3d_from_outside(installed: Path, tmp_path: Path) -> None:
    r = _run(installed, "walk", "rotto", "--duration", "1", "--quiet", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "walking" and summary["duration_s"] == 1.0
    assert summary["support_changes"] > 0


def test_a_bolt_step_and_its_robot_from_outside(installed: Path, tmp_path: Path) -> None:
    """Another robot with only the wheel installed: example-robot-data's Bolt found by name,
    its step solved (non-zero length) and written with the robot embedded; `robot show`
    says what was inferred."""
    r = _run(installed, "robot", "show", "bolt", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["feet"] == {"left": "FL_FOOT", "right": "FR_FOOT"} and doc["mirror"]
    r = _run(installed, "ballistic", "solve", "--robot", "bolt", "-o", "bolt.h5", "--json",
             cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["converged"] and (tmp_path / "bolt.h5").is_file()
    r = _run(installed, "gait", "show", "bolt.h5", cwd=tmp_path)
    assert r.returncode == 0 and "bolt left stance" in r.stdout, r.stdout + r.stderr
