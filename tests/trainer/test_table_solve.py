"""The score-table solver: backups against hand computation, resume, and the table as a
policy in the closed-loop evaluator."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch
from acas_dqn_ros.core.actions import ACTION_NAMES, COC, NUM_ACTIONS
from acas_dqn_ros.core.advisor import MODE_ADVISORY, Advisor, CoherenceCosts
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig
from acas_dqn_ros.core.evaluate import evaluate_policies
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.table import NodesWarp, ScoreTablePolicy, TableGridConfig, UniformGrid, load_table
from acas_trainer.table_solve import SolveConfig, TableSolver, noise_quadrature, solve, speed_transition

TINY = TableGridConfig(n_xy=7, n_psi=5, n_v_own=2, n_v_int=2)  # x, y every 1000 m; psi every 90 deg


def _state_index(solver, x, y, psi, v_own, v_int):
    axes = solver.grid.axes()
    idx = [int(np.argmin(np.abs(a - v))) for a, v in zip(axes, (x, y, psi, v_own, v_int))]
    flat = int(np.ravel_multi_index(idx, solver.grid.shape))
    return int(np.searchsorted(solver.active_index, flat)), flat


def test_first_backup_is_the_hand_computed_reward():
    solver = TableSolver(SolveConfig(grid=TINY, policy_kind="memoryless"), progress=False)
    row, _ = _state_index(solver, 1000.0, 0.0, math.pi, 10.0, 10.0)  # head-on, 1000 m ahead
    q = solver.backup(torch.zeros(solver.grid.size, NUM_ACTIONS)).numpy()[row]
    # closing at 20 m/s for 5 s: the segment's closest point is 900 m
    r1 = -1.0 / (1.0 + math.exp((900.0 - 500.0) / 100.0))
    assert q[COC] == pytest.approx(r1, abs=1e-6)
    assert q[ACTION_NAMES.index("STRAIGHT")] == pytest.approx(r1 - 0.03, abs=1e-6)
    assert q[ACTION_NAMES.index("LEFT_20")] == pytest.approx(r1 - 0.0002 * 400.0 - 0.03, abs=1e-6)


def _naive_interpolate(axes, values, point):
    """Multilinear interpolation written out corner by corner (independent of UniformGrid)."""
    lower, frac = [], []
    for a, p in zip(axes, point):
        p = min(max(p, a[0]), a[-1])
        i = min(int((p - a[0]) // (a[1] - a[0])), len(a) - 2)
        lower.append(i)
        frac.append((p - a[i]) / (a[i + 1] - a[i]))
    total = 0.0
    for corner in itertools.product((0, 1), repeat=len(axes)):
        w = np.prod([f if c else 1.0 - f for c, f in zip(corner, frac)])
        total += w * values[tuple(i + c for i, c in zip(lower, corner))]
    return total


@pytest.mark.parametrize("kind", ["memoryless", "coherent"])
@pytest.mark.parametrize("state", [(1000.0, 1000.0, math.pi / 2, 20.0, 10.0), (-2000.0, 0.0, 0.0, 10.0, 20.0),
                                   (0.0, -1000.0, -math.pi, 20.0, 20.0)])
def test_backup_matches_the_expectation_written_out(state, kind):
    """E over every bank x own-speed x intruder-speed sigma point, successors through the
    core model's transition and interpolated corner by corner, against the solver's
    factored sparse backup. Coherent: output m is backed up under its advisory, and the
    successor's utility is max over a' of R_c[m, a'] + G(s', next mode)."""
    config = SolveConfig(grid=TINY, gamma=0.9, policy_kind=kind)
    solver = TableSolver(config, progress=False)
    model = EncounterModel(config.model)
    space = solver.space
    q = np.random.default_rng(3).uniform(-1.0, 0.0, size=(solver.grid.size, space.n_outputs)).astype(np.float32)
    q[~solver.active] = 0.0
    got = solver.backup(torch.from_numpy(q.copy())).numpy()
    row, flat = _state_index(solver, *state)
    axes = solver.grid.axes()
    x, y, psi, vo, vi = solver.grid.points()[flat]
    s = np.array([math.hypot(x, y), math.atan2(y, x), psi, vo, vi])
    zb, wb = noise_quadrature("sigma", config.bank_points, None)
    zs, ws = noise_quadrature("sigma", config.speed_points, None)
    for j in range(space.n_outputs):
        a = int(MODE_ADVISORY[j]) if kind == "coherent" else j
        utility = (q[:, space.column[j]] + space.rewards[j]).max(axis=1)  # column[j]: identity when memoryless
        utility[~solver.active] = 0.0
        utility = utility.reshape(solver.grid.shape)
        expected = 0.0
        for (z1, w1), (z2, w2), (z3, w3) in itertools.product(zip(zb, wb), zip(zs, ws), zip(zs, ws)):
            nxt, reward, _, terminal = model.transition(s, a, z1, z2, z3)
            value = 0.0 if terminal else _naive_interpolate(
                axes, utility, (nxt[0] * math.cos(nxt[1]), nxt[0] * math.sin(nxt[1]), nxt[2], nxt[3], nxt[4]))
            expected += w1 * w2 * w3 * (float(reward) + config.gamma * value)
        assert got[row, j] == pytest.approx(expected, abs=2e-5), space.output_names[j]


def test_speed_transition_is_a_probability_and_keeps_the_mean_inside():
    model = EncounterModel()
    speeds = np.linspace(10.0, 20.0, 5)
    z, w = noise_quadrature("sigma", 3, None)
    own_walk = lambda v, zz: model.next_speed(v, zz, "ownship")  # noqa: E731
    t = speed_transition(own_walk, UniformGrid([10.0], [20.0], [5]), z, w)
    np.testing.assert_allclose(t.sum(axis=1), 1.0)
    assert (t >= 0).all()
    assert t[2] @ speeds == pytest.approx(15.0)  # middle speed: symmetric noise, no clipping
    assert t[0] @ speeds > 10.5  # the clipped walk pulls the lower edge inward (10.58)
    # uneven nodes (a wide intruder envelope): still a probability, and the mean kept where no clip
    nodes = (0.0, 5.0, 10.0, 20.0, 40.0, 80.0)
    wide = EncounterModel(EncounterModelConfig(intruder_speed_min_mps=0.0, intruder_speed_max_mps=80.0))
    axis = UniformGrid([0.0], [80.0], [len(nodes)], [NodesWarp(nodes)])
    np.testing.assert_allclose(axis.axes()[0], nodes)
    t = speed_transition(lambda v, zz: wide.next_speed(v, zz, "intruder"), axis, z, w)
    np.testing.assert_allclose(t.sum(axis=1), 1.0)
    assert (t >= 0).all() and t[3] @ np.array(nodes) == pytest.approx(20.0)


def test_tapered_speed_walk_keeps_every_grid_speed_on_average():
    """speed_noise_edge_sds = sqrt(3): the 3-point quadrature never crosses an edge, so the
    expected next speed is the speed itself at every node (the edges are absorbing), while the
    middle keeps the full noise."""
    model = EncounterModel(EncounterModelConfig(speed_noise_edge_sds=math.sqrt(3.0)))
    speeds = np.linspace(10.0, 20.0, 5)
    z, w = noise_quadrature("sigma", 3, None)
    t = speed_transition(lambda v, zz: model.next_speed(v, zz, "ownship"), UniformGrid([10.0], [20.0], [5]), z, w)
    np.testing.assert_allclose(t.sum(axis=1), 1.0)
    np.testing.assert_allclose(t @ speeds, speeds, atol=1e-12)
    assert t[0, 0] == pytest.approx(1.0) and t[4, 4] == pytest.approx(1.0)
    clipped = speed_transition(lambda v, zz: EncounterModel().next_speed(v, zz, "ownship"),
                               UniformGrid([10.0], [20.0], [5]), z, w)
    np.testing.assert_array_equal(t[2], clipped[2])  # 5 m/s from both edges: the same noise
    # sampled steps: no drift near an edge, and never past it
    rng = np.random.default_rng(3)
    near_edge = np.full(400_000, 11.0)
    stepped = model.next_speed(near_edge, rng.standard_normal(near_edge.shape), "ownship")
    assert abs(stepped.mean() - 11.0) < 0.02 and stepped.min() >= 10.0  # (the clip past 3 sds: +0.01)
    assert EncounterModel().next_speed(near_edge, rng.standard_normal(near_edge.shape), "ownship").mean() > 11.2


def test_killed_solve_resumes_to_the_same_table(tmp_path):
    config = SolveConfig(grid=TINY, max_sweeps=4, checkpoint_every_s=0.0)
    first = solve(config, tmp_path / "resumed", progress=False)
    assert first["sweeps"] == 4 and not first["converged"]
    config.max_sweeps = 2000
    resumed = solve(config, tmp_path / "resumed", resume=True, progress=False)
    fresh = solve(config, tmp_path / "fresh", progress=False)
    assert resumed["converged"] and resumed["sweeps"] == fresh["sweeps"]
    np.testing.assert_array_equal(load_table(tmp_path / "resumed" / "table.npz").q_values,
                                  load_table(tmp_path / "fresh" / "table.npz").q_values)
    changed = SolveConfig(grid=TINY, gamma=0.9)
    with pytest.raises(ValueError, match="another config"):
        solve(changed, tmp_path / "resumed", resume=True, progress=False)


def test_a_mixture_of_intruder_kinds_is_the_share_weighted_mean_of_the_two_solves(tmp_path):
    """QMDP over the intruder's kind: the table is share * Q(straight intruder) + (1 - share) *
    Q(turning intruder), each kind solved as its own one-kind config would be."""
    turning = EncounterModelConfig(intruder_bank_noise_deg=10.0)
    config = SolveConfig(grid=TINY, model=turning, straight_intruder_share=0.3, tolerance=1e-6)
    summary = solve(config, tmp_path / "mix", progress=False)
    assert summary["converged"] and summary["straight_intruder_share"] == 0.3
    solve(SolveConfig(grid=TINY, model=turning, tolerance=1e-6), tmp_path / "turning", progress=False)
    solve(SolveConfig(grid=TINY, model=EncounterModelConfig(), tolerance=1e-6), tmp_path / "straight", progress=False)
    mix, q_turning, q_straight = (load_table(tmp_path / name / "table.npz") for name in ("mix", "turning", "straight"))
    np.testing.assert_array_equal(load_table(tmp_path / "mix" / "kind_turning" / "table.npz").q_values,
                                  q_turning.q_values)
    np.testing.assert_array_equal(load_table(tmp_path / "mix" / "kind_straight" / "table.npz").q_values,
                                  q_straight.q_values)
    expected = 0.3 * q_straight.q_values.astype(np.float64) + 0.7 * q_turning.q_values.astype(np.float64)
    step = mix.metadata["storage"]["scale"]
    np.testing.assert_allclose(mix.q_values, expected, atol=step)
    assert mix.model_config.intruder_bank_noise_deg == 10.0
    assert mix.metadata["solve_config"]["straight_intruder_share"] == 0.3
    # resumed after both kinds are solved: the same table, nothing solved again
    again = solve(config, tmp_path / "mix", resume=True, progress=False)
    np.testing.assert_array_equal(load_table(tmp_path / "mix" / "table.npz").q_values, mix.q_values)
    assert again["kinds"] == summary["kinds"]
    with pytest.raises(ValueError, match="another config"):
        solve(SolveConfig(grid=TINY, model=turning, straight_intruder_share=0.5), tmp_path / "mix", resume=True,
              progress=False)
    # a straight model has one kind (a sweep over the intruder's bank noise reaches 0): one solve
    solve(SolveConfig(grid=TINY, straight_intruder_share=0.3, tolerance=1e-6), tmp_path / "one", progress=False)
    assert not (tmp_path / "one" / "kind_straight").exists()
    np.testing.assert_array_equal(load_table(tmp_path / "one" / "table.npz").q_values, q_straight.q_values)


def test_a_table_knows_whether_it_was_solved_from_a_config(tmp_path):
    """What ./setup.sh asks before it keeps a table: the table's own record against the yaml
    (run-only fields such as the thread count aside)."""
    import yaml
    from acas_trainer.table_solve import table_matches_config

    config = SolveConfig(grid=TINY, tolerance=1e-4)
    solve(config, tmp_path / "t", progress=False)
    table = tmp_path / "t" / "table.npz"
    written = tmp_path / "same.yaml"
    written.write_text(yaml.safe_dump({"grid": {"n_xy": 7, "n_psi": 5, "n_v_own": 2, "n_v_int": 2},
                                       "tolerance": 1e-4, "threads": 1}))
    assert table_matches_config(table, written)
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump({"grid": {"n_xy": 7, "n_psi": 5, "n_v_own": 2, "n_v_int": 2},
                                     "tolerance": 1e-4, "gamma": 0.9}))
    assert not table_matches_config(table, other)
    (tmp_path / "broken.npz").write_bytes(b"not a table")
    assert not table_matches_config(tmp_path / "broken.npz", written)
    assert not table_matches_config(tmp_path / "missing.npz", written)


@pytest.mark.parametrize("kind", ["coherent", "memoryless"])
def test_solved_table_beats_coc_in_the_closed_loop(tmp_path, kind):
    config = SolveConfig(grid=TableGridConfig(n_xy=25, n_psi=19, n_v_own=2, n_v_int=2), policy_kind=kind)
    summary = solve(config, tmp_path / "table", progress=False)
    assert summary["converged"] and summary["policy_kind"] == kind
    policy = ScoreTablePolicy.from_file(tmp_path / "table" / "table.npz")
    assert policy.output_space.kind == kind
    model = EncounterModel(policy.model_config)
    sets = [EncounterSetConfig("conflict", 3000, 11), EncounterSetConfig(
        "benign", 3000, 12, miss_min_m=1500.0, miss_max_m=3000.0, start_inside_range=False)]
    report = evaluate_policies([Advisor(policy, 0.0)], model, sets)["policies"]
    assert report["table"]["conflict"]["p_nmac"] < 0.25 * report["COC"]["conflict"]["p_nmac"]
    assert report["table"]["benign"]["alert_rate"] < 0.5
    if kind == "coherent":
        assert report["table"]["conflict"]["reversal_rate"] < 0.05
        assert report["table"]["conflict"]["alerts_per_encounter"] < 1.3


def test_coherent_solve_without_costs_is_the_memoryless_solve(tmp_path):
    """With every coherence cost 0 the mode cannot matter: G(s, m) = Q(s, advisory of m)."""
    grid = TableGridConfig(n_xy=13, n_psi=9, n_v_own=2, n_v_int=2)
    free = CoherenceCosts(reversal=0, alert_onset=0, strengthen=0, weaken=0, coc_reward=0)
    solve(SolveConfig(grid=grid, policy_kind="coherent", costs=free, tolerance=1e-6), tmp_path / "c", progress=False)
    solve(SolveConfig(grid=grid, policy_kind="memoryless", tolerance=1e-6), tmp_path / "m", progress=False)
    g = load_table(tmp_path / "c" / "table.npz").q_values
    q = load_table(tmp_path / "m" / "table.npz").q_values
    np.testing.assert_allclose(g, q[..., MODE_ADVISORY], atol=2e-4)


def test_sigkilled_solve_resumes_from_its_checkpoint(tmp_path):
    """A solve killed with SIGKILL mid-run resumes from its last checkpoint to the very
    table an uninterrupted solve gives."""
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["--grid.n_xy", "31", "--grid.n_psi", "25", "--grid.n_v_own", "2", "--grid.n_v_int", "2",
            "--checkpoint_every_s", "0", "--no-progress"]
    run = [sys.executable, "-m", "acas_trainer.table_solve", *args]
    killed = tmp_path / "killed"
    proc = subprocess.Popen(run + ["--out", str(killed)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ckpt = killed / "checkpoint.npz"
    deadline = time.monotonic() + 120
    sweep = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if ckpt.exists():
            try:
                with np.load(ckpt) as ck:
                    sweep = int(ck["sweep"])
            except (OSError, ValueError, KeyError):
                sweep = 0
            if sweep >= 3:
                break
        time.sleep(0.02)
    assert proc.poll() is None, "the solve finished before it could be killed: use a larger grid"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "table.npz").exists()
    refused = subprocess.run(run + ["--out", str(killed)], capture_output=True, text=True)
    assert refused.returncode != 0 and f"--resume {killed}" in refused.stderr  # never overwrites a run
    subprocess.run(run + ["--resume", str(killed)], check=True, capture_output=True)
    subprocess.run(run + ["--out", str(tmp_path / "fresh")], check=True, capture_output=True)
    np.testing.assert_array_equal(load_table(killed / "table.npz").q_values,
                                  load_table(tmp_path / "fresh" / "table.npz").q_values)
    with open(killed / "solve_log.csv") as fh:
        sweeps = [int(line.split(",")[0]) for line in fh.read().splitlines()[1:]]
    assert sweeps == list(range(1, len(sweeps) + 1))  # no sweep logged twice


def test_ship_puts_a_converged_table_where_the_node_looks_and_refuses_an_unconverged_one(tmp_path, monkeypatch):
    """`acas-solve-table ... --ship VARIANT` (the command setup.sh runs and the node's error
    names) copies the table to default_table_path(VARIANT) and the repository's weights
    folder; a solve that did not converge is not shipped."""
    import yaml
    from acas_trainer import table_solve
    installed = tmp_path / "site" / "score_table_coherent.npz"
    installed.parent.mkdir()
    monkeypatch.setattr(table_solve, "default_table_path", lambda variant: installed)
    repo = tmp_path / "repo"
    (repo / table_solve.REPOSITORY_WEIGHTS_DIR).mkdir(parents=True)
    monkeypatch.chdir(repo)
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump({"grid": {"n_xy": 7, "n_psi": 5, "n_v_own": 2, "n_v_int": 2},
                                      "max_sweeps": 2}))
    assert table_solve.main(["--config", str(config), "--out", "runs/t1", "--ship", "coherent", "--no-progress"]) == 2
    assert not installed.exists()
    config.write_text(config.read_text().replace("max_sweeps: 2", "max_sweeps: 2000"))
    assert table_solve.main(["--config", str(config), "--out", "runs/t2", "--ship", "coherent", "--no-progress"]) == 0
    in_repo = repo / table_solve.REPOSITORY_WEIGHTS_DIR / "score_table_coherent.npz"
    made = load_table(repo / "runs" / "t2" / "table.npz").q_values
    np.testing.assert_array_equal(load_table(installed).q_values, made)
    np.testing.assert_array_equal(load_table(in_repo).q_values, made)


def test_the_kinds_tables_mixed_online_by_the_belief_in_the_closed_loop(tmp_path):
    """A solve over the intruder's kind flown with its belief updated from the intruder's
    track: the prior's mixture is the stored table's (to quantization), the shares are the
    kinds' own tables, and in a closed-loop run every advisory is the one of the belief the
    intruder's banks so far give."""
    from acas_dqn_ros.core.kind_belief import KindBelief
    from acas_dqn_ros.core.policy import load_policy_file
    from acas_dqn_ros.core.rollouts import simulate

    turning = EncounterModelConfig(intruder_bank_noise_deg=10.0)
    solve(SolveConfig(grid=TINY, model=turning, straight_intruder_share=0.3, tolerance=1e-6), tmp_path / "mix",
          progress=False)
    policy = load_policy_file(tmp_path / "mix")
    assert policy.kind_belief.config.prior_straight == 0.3
    mix = ScoreTablePolicy(load_table(tmp_path / "mix" / "table.npz"))
    states = EncounterModel(turning).random_states(200, np.random.default_rng(0))
    np.testing.assert_allclose(policy.values(states), mix.values(states), atol=2 * mix.table.metadata["storage"]["scale"])
    for share, table in ((1.0, "kind_straight"), (0.0, "kind_turning")):
        one = ScoreTablePolicy(load_table(tmp_path / "mix" / table / "table.npz"))
        np.testing.assert_allclose(policy.values(states, kind_share=np.full(200, share)), one.values(states), atol=1e-9)
    with pytest.raises(Exception, match="kind_straight"):
        load_policy_file(tmp_path)
    from acas_dqn_ros.core.policy import with_bands
    with pytest.raises(Exception, match="only the main policy can"):  # a band is answered at a fixed share
        with_bands(mix, [tmp_path / "mix"])

    advisor = Advisor(policy)
    model = EncounterModel(turning)
    rng = np.random.default_rng(1)
    n, steps = 300, 12
    start = model.random_states(n, rng)
    start[:, 0] = rng.uniform(300.0, 1500.0, n)
    banks = np.where(np.arange(n)[:, None] % 2 == 0, 0.0, rng.normal(0.0, 10.0, (n, steps)))
    run = simulate(advisor, model, start, rng.standard_normal((3, n, steps)), record=True, intruder_bank_deg=banks)
    belief = KindBelief(turning)
    share = belief.initial(n)
    differ = 0
    for t in range(steps):
        codes, _, _ = advisor.decide(run.states[t], run.modes[t], kind_share=share)
        np.testing.assert_array_equal(codes, run.actions[t])
        differ += int(np.sum(codes != advisor.decide(run.states[t], run.modes[t])[0]))
        share = belief.update(share, model.intruder_turn_rad(banks[:, t], run.states[t, :, 4]), run.states[t, :, 4])
    assert share[::2].min() > 0.9 and share[1::2].mean() < 0.3
    assert differ > 0  # the belief moved some advisories away from the prior's


def test_a_track_seen_before_the_encounter_starts_its_belief_there(tmp_path):
    """The evaluator's track history: the encounters and their noise do not change; a straight
    intruder seen for three periods starts believed straight, a randomly banking one turning,
    and a policy without a belief flies as before."""
    from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set
    from acas_dqn_ros.core.intruders import IntruderModel
    from acas_dqn_ros.core.policy import load_policy_file
    from acas_dqn_ros.core.rollouts import fly

    turning = EncounterModelConfig(intruder_bank_noise_deg=10.0)
    solve(SolveConfig(grid=TINY, model=turning, straight_intruder_share=0.3, tolerance=1e-6), tmp_path / "mix",
          progress=False)
    model = EncounterModel(turning)
    cold, warm = (make_encounter_set(EncounterSetConfig(n_encounters=400, track_history_periods=k), model)
                  for k in (0, 3))
    np.testing.assert_array_equal(cold.initial_states, warm.initial_states)
    np.testing.assert_array_equal(cold.noise, warm.noise)
    random_turns = IntruderModel.of("random_turn_10deg", "random_turn", bank_noise_deg=10.0)
    np.testing.assert_array_equal(warm.history_banks(IntruderModel()), np.zeros((400, 3)))
    assert warm.history_banks(random_turns).shape == (400, 3) and warm.history_banks(random_turns).std() > 5.0
    belief_policy = Advisor(load_policy_file(tmp_path / "mix"))
    plain = Advisor(ScoreTablePolicy(load_table(tmp_path / "mix" / "table.npz")))
    moved = 0
    for intruder in (IntruderModel(), random_turns):
        np.testing.assert_array_equal(fly(plain, model, cold, intruder).actions, fly(plain, model, warm, intruder).actions)
        moved += int(np.sum(fly(belief_policy, model, cold, intruder).actions
                            != fly(belief_policy, model, warm, intruder).actions))
    assert moved > 0
    with pytest.raises(ValueError, match="track_history_periods"):
        EncounterSetConfig(track_history_periods=-1)
