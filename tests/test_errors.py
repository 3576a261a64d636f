"""Bad input gives a RottoError subclass that names the problem and the valid choices."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import model

from ballistic.dofsets import stage_stance
from rotto_dyn.errors import (
    DimensionError,
    RottoError,
    UnknownJointError,
    UnknownModelError,
    URDFError,
)
from rotto_dyn.model import load_model
from walking.cli import main


def test_unknown_model_names_the_choices() -> None:
    with pytest.raises(UnknownModelError) as exc:
        load_model("rottoo")
    assert isinstance(exc.value, RottoError)
    assert "rottoo" in str(exc.value) and "five_link" in str(exc.value)


def test_malformed_urdf(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(URDFError) as exc:
        load_model(bad)
    assert "bad.urdf" in str(exc.value)
    dangling = tmp_path / "dangling.urdf"
    dangling.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='b'/><axis xyz='0 1 0'/><limit lower='-1' upper='1' effort='1' "
        "velocity='1'/></joint></robot>"
    )
    with pytest.raises(URDFError):
        load_model(dangling)


@pytest.mark.parametrize("method", ["rnea", "aba"])
def test_wrong_sizes(method: str) -> None:
    r = model("five_link")
    st = r.stance("left")
    good = np.zeros(5)
    with pytest.raises(DimensionError) as exc:
        getattr(st, method)(np.zeros(4), good, good)
    assert "q has shape (4,), expected (5,)" in str(exc.value)
    with pytest.raises(DimensionError):
        getattr(st, method)(good, np.zeros(6), good)
    with pytest.raises(DimensionError):
        st.mass_matrix(np.zeros(3))
    with pytest.raises(DimensionError):
        st.to_floating(np.zeros(2))


def test_unknown_joint_in_lock_list() -> None:
    r = model("rotto")
    with pytest.raises(UnknownJointError) as exc:
        r.stance("left", lock={"left_knee": 0.0})
    assert "left_knee" in str(exc.value) and "left_knee_pitch" in str(exc.value)
    with pytest.raises(RottoError):
        stage_stance(r, "left", 6)
    with pytest.raises(RottoError):
        r.stance("middle")  # type: ignore[arg-type]


def test_cli_reports_errors_without_traceback(capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit):
        main(["nonsense"])
    assert main(["models", "--json"]) == 0
    assert '"rotto"' in capsys.readouterr().out
