"""acas-compare: the agreement metric, the conflict region, and the report end to end."""
from __future__ import annotations

import numpy as np
import pytest
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.compare import main
from acas_trainer.compare.figures import agreement, conflict_region_states, range_rate_mps


def test_agreement_on_known_inputs():
    a = np.array([0, 1, 5, 5, 2])  # RIGHT_20, RIGHT_10, COC, COC, STRAIGHT
    b = np.array([0, 3, 5, 1, 2])  # RIGHT_20, LEFT_10, COC, RIGHT_10, STRAIGHT
    got = agreement(a, b)
    assert got["advisory"] == pytest.approx(3 / 5)
    assert got["alert"] == pytest.approx(4 / 5)
    assert got["sense"] == pytest.approx(2 / 3)  # both alert at 0, 1, 4; senses agree at 0 and 4
    assert got["alert_rate_a"] == pytest.approx(3 / 5) and got["alert_rate_b"] == pytest.approx(4 / 5)
    assert agreement(a, a)["advisory"] == 1.0
    with pytest.raises(ValueError):
        agreement(a, b[:3])


def test_range_rate_and_conflict_region():
    head_on = np.array([[1000.0, 0.0, np.pi, 10.0, 10.0]])
    parallel = np.array([[1000.0, np.pi / 2, 0.0, 15.0, 15.0]])
    assert range_rate_mps(head_on)[0] == pytest.approx(-20.0)
    assert range_rate_mps(parallel)[0] == pytest.approx(0.0, abs=1e-9)
    states = conflict_region_states(EncounterModel(), 5000, np.random.default_rng(0))
    assert len(states) == 5000
    assert (states[:, 0] < 1500.0).all() and (range_rate_mps(states) < 0).all()


def test_compare_writes_the_report(tmp_path):
    assert main(["--out", str(tmp_path), "--encounters", "400", "--states", "2000", "--coc-margin", "0"]) == 0
    text = (tmp_path / "compare.md").read_text()
    for heading in ("## Memory", "## Making the policy", "## Policy agreement", "## Closed loop",
                    "## Policy maps"):
        assert heading in text
    for png in ("agreement.png", "closed_loop.png", "policy_head_on.png", "policy_crossing.png",
                "table_convergence.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_an_incomplete_comparison_is_reported(tmp_path):
    from acas_trainer.compare import missing_figures

    figures = {"closed_loop": {"policies": {"dqn": {"conflict": {"p_nmac": float("nan")}}}},
               "agreement": {"uniform": {"same_advisory": 1.5}}, "memory": {"mb": 1.0}, "time": {},
               "lookup_per_s": {"dqn": float("inf")}}
    problems = missing_figures(figures, tmp_path)
    assert any("agreement.png not written" in p for p in problems)
    assert any("policy dqn: no NMAC probability" in p for p in problems)
    assert any("agreement in uniform outside 0..1" in p for p in problems)
    assert any("lookup_per_s: a figure is not a number" in p for p in problems)
