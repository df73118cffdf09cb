"""The score table's grid, interpolation, file format and policy (core, ROS-free)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from acas_dqn_ros.core.actions import COC, NUM_ACTIONS
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.policy import default_table_path, load_policy_file
from acas_dqn_ros.core.table import (
    ScoreTablePolicy,
    TableFileError,
    TableGridConfig,
    UniformGrid,
    grid_points_to_states,
    load_table,
    save_table,
    states_to_grid_points,
)

from ..conftest import REPO_ROOT

SMALL = TableGridConfig(n_xy=5, n_psi=7, n_v_own=2, n_v_int=3)


def test_interpolation_is_exact_at_grid_points():
    grid = SMALL.grid(EncounterModelConfig())
    values = np.random.default_rng(0).normal(size=(grid.size, NUM_ACTIONS))
    got = grid.interpolate(values, grid.points())
    np.testing.assert_allclose(got, values, rtol=0, atol=1e-12)


def test_interpolation_is_linear_between_grid_points():
    grid = UniformGrid((0.0, -1.0), (4.0, 1.0), (5, 3))
    values = np.random.default_rng(1).normal(size=grid.shape)
    # along x between nodes (1, 0) and (2, 0): a straight line
    for t in (0.0, 0.25, 0.5, 0.9):
        got = grid.interpolate(values, np.array([[1.0 + t, -1.0]]))[0]
        assert got == pytest.approx((1 - t) * values[1, 0] + t * values[2, 0], abs=1e-12)
    # a function linear in each coordinate is reproduced exactly everywhere in the box
    f = lambda x, y: 2.0 + 3.0 * x - 1.5 * y + 0.5 * x * y  # noqa: E731
    pts = grid.points()
    exact = f(pts[:, 0], pts[:, 1])
    queries = np.random.default_rng(2).uniform((0, -1), (4, 1), size=(500, 2))
    np.testing.assert_allclose(grid.interpolate(exact, queries), f(queries[:, 0], queries[:, 1]), atol=1e-12)


def test_interpolation_clamps_points_outside_the_box():
    grid = UniformGrid((0.0,), (2.0,), (3,))
    values = np.array([1.0, 2.0, 4.0])
    got = grid.interpolate(values, np.array([[-5.0], [9.0], [np.nan]]))
    np.testing.assert_allclose(got, [1.0, 4.0, 1.0])


def test_a_warped_grid_is_fine_near_the_ownship_and_reads_back_what_it_stores(tmp_path):
    wide = EncounterModelConfig(intruder_speed_min_mps=0.0, intruder_speed_max_mps=80.0, range_max_m=9000.0)
    config = TableGridConfig(n_xy=41, xy_extent_m=9000.0, n_psi=5, n_v_own=2, xy_core_m=400.0,
                             v_int_nodes_mps=[0.0, 10.0, 20.0, 40.0, 80.0])
    assert config.n_v_int == 5
    grid = config.grid(wide)
    x = grid.axes()[0]
    assert x[0] == pytest.approx(-9000.0) and x[-1] == pytest.approx(9000.0) and x[20] == pytest.approx(0.0, abs=1e-9)
    steps = np.diff(x)
    assert steps[20] < 100.0 < 1000.0 < steps[0]  # under 100 m at the ownship, over 1 km at the edge
    values = np.random.default_rng(3).normal(size=(grid.size, NUM_ACTIONS))
    np.testing.assert_allclose(grid.interpolate(values, grid.points()), values, atol=1e-9)
    # between two speed nodes the read is linear in the speed
    v = np.array([[500.0, 0.0, 0.0, 10.0, 20.0], [500.0, 0.0, 0.0, 10.0, 40.0], [500.0, 0.0, 0.0, 10.0, 25.0]])
    a, b, mid = grid.interpolate(values, v)
    np.testing.assert_allclose(mid, 0.75 * a + 0.25 * b, atol=1e-9)
    q = np.random.default_rng(4).uniform(-1, 0, size=grid.shape + (NUM_ACTIONS,)).astype(np.float32)
    path = save_table(tmp_path / "wide.npz", q, config, wide, quantize=False)
    table = load_table(path)
    assert table.grid_config == config and table.model_config.intruder_speed_range_mps == (0.0, 80.0)
    np.testing.assert_allclose(table.lookup(grid_points_to_states(grid.points()[:50])), q.reshape(-1, NUM_ACTIONS)[:50],
                               atol=1e-5)
    with pytest.raises(ValueError, match="must run from the model's intruder envelope"):
        TableGridConfig(v_int_nodes_mps=[5.0, 80.0]).grid(wide)


def test_grid_and_state_coordinates_round_trip():
    states = np.array([[1000.0, 0.5, -2.0, 12.0, 18.0], [10.0, -3.0, 3.0, 10.0, 20.0]])
    np.testing.assert_allclose(grid_points_to_states(states_to_grid_points(states)), states, atol=1e-9)


def _table_values(seed=0):
    grid = SMALL.grid(EncounterModelConfig())
    return np.random.default_rng(seed).uniform(-1.2, 0.0, size=grid.shape + (NUM_ACTIONS,)).astype(np.float32)


@pytest.mark.parametrize("quantize", [True, False])
def test_table_file_round_trip(tmp_path, quantize):
    q = _table_values()
    path = save_table(tmp_path / "t.npz", q, SMALL, EncounterModelConfig(), quantize=quantize, note="x")
    table = load_table(path)
    step = (q.max() - q.min()) / 65535.0
    np.testing.assert_allclose(table.q_values, q, atol=step if quantize else 0.0)
    assert table.metadata["note"] == "x" and table.metadata["grid"]["n_psi"] == 7
    assert table.grid_config == SMALL and table.model_config == EncounterModelConfig()


def test_table_policy_reads_the_table(tmp_path):
    q = _table_values()
    path = save_table(tmp_path / "t.npz", q, SMALL, EncounterModelConfig(), quantize=False)
    policy = load_policy_file(path)
    assert isinstance(policy, ScoreTablePolicy) and policy.name == "t"
    grid = SMALL.grid(EncounterModelConfig())
    pts = grid.points()[::7]
    inside = np.hypot(pts[:, 0], pts[:, 1]) > 0  # theta is undefined at the origin
    states = grid_points_to_states(pts[inside])
    np.testing.assert_allclose(policy.values(states), q.reshape(-1, NUM_ACTIONS)[::7][inside], atol=1e-5)


def test_table_file_errors_say_what_is_wrong(tmp_path):
    with pytest.raises(TableFileError, match="not found"):
        load_table(tmp_path / "missing.npz")
    good = save_table(tmp_path / "good.npz", _table_values(), SMALL, EncounterModelConfig())
    data = good.read_bytes()
    (tmp_path / "truncated.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(TableFileError, match="truncated"):
        load_table(tmp_path / "truncated.npz")
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["metadata_json"].tobytes())
    meta["actions"] = meta["actions"][::-1]
    arrays["metadata_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "reordered.npz", **arrays)
    with pytest.raises(TableFileError, match="action order"):
        load_table(tmp_path / "reordered.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(TableFileError, match="not an acas-dqn-score-table"):
        load_table(tmp_path / "other.npz")


@pytest.mark.parametrize("variant", ["paper", "coherent"])
def test_shipped_table_carries_the_config_that_made_it(variant):
    table = load_table(default_table_path(variant))
    preset = yaml.safe_load((REPO_ROOT / "config" / "table" / f"{variant}.yaml").read_text())
    solve_config = table.metadata["solve_config"]
    for key in ("gamma", "noise_quadrature", "bank_points", "speed_points", "tolerance", "seed", "policy_kind"):
        assert solve_config[key] == preset[key], key
    assert {k: solve_config["grid"][k] for k in preset["grid"]} == preset["grid"]
    if "costs" in preset:
        assert solve_config["costs"] == preset["costs"]
    assert table.metadata["solve_summary"]["converged"]
    assert table.output_space.kind == preset["policy_kind"]
    advisor = Advisor(ScoreTablePolicy(table), 0.0)
    head_on_close = np.array([[1200.0, 0.1, np.pi, 15.0, 15.0]])  # 40 s to go, slightly left
    far = np.array([[2900.0, 0.0, 0.0, 15.0, 15.0]])  # ahead, same speed and heading: no threat
    assert advisor.decide(head_on_close, INITIAL_MODE)[0][0] != COC
    assert advisor.decide(far, INITIAL_MODE)[0][0] == COC


def test_a_missing_table_made_on_demand_names_the_command_that_makes_it(tmp_path):
    from acas_dqn_ros.core.policy import load_policy_file, table_make_command
    with pytest.raises(TableFileError, match="not found") as err:
        load_policy_file(tmp_path / "score_table_coherent.npz")
    assert table_make_command("coherent") in str(err.value)
    assert table_make_command("coherent").startswith("acas-solve-table --config config/table/coherent.yaml ")
    with pytest.raises(TableFileError) as other:
        load_policy_file(tmp_path / "score_table_paper.npz")  # tracked: no command to make it
    assert "acas-solve-table" not in str(other.value)
