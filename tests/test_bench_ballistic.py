"""bench/ballistic.py runs in quick mode and writes the expected JSON."""

from __future__ import annotations

from pathlib import Path

from conftest import run_bench


def test_ballistic_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("ballistic.py", tmp_path / "ballistic.json")
    assert "fd/exact" in stdout
    for key in ("environment", "mode", "five_link", "ladder", "jacobian", "lm_vs_ipopt", "goals"):
        assert key in data, key
    assert data["mode"]["quick"] is True
    # quick mode: the 2 degree direct solve, the 5-DOF Jacobians, nothing else
    assert data["ladder"] is None and data["lm_vs_ipopt"] is None
    (solve,) = data["five_link"]
    for key in ("case", "wall_s", "nfev", "njev", "iterations", "residual", "converged"):
        assert key in solve, key
    assert solve["converged"] and solve["residual"] <= 1e-9
    (jac,) = data["jacobian"]
    assert jac["dofs"] == 5
    for key in ("exact_ms", "fd_ms", "ratio", "rel_diff", "rel_diff_by_step", "best_rel_diff"):
        assert key in jac, key
    assert jac["exact_ms"] > 0 and jac["fd_ms"] > 0
    # the exact Jacobian agrees with central differences at some step
    assert jac["best_rel_diff"] < 1e-4
    assert "jacobian_agreement" in data["goals"]
