"""acas-distill: a solved table compressed into a network with the table's output space,
agreeing with it, and a killed run resuming to the uninterrupted run's weights."""
import numpy as np
import pytest
import torch

from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_dqn_ros.core.table import ScoreTablePolicy, TableGridConfig
from acas_trainer import distill as distill_module
from acas_trainer.distill import DistillConfig, distill
from acas_trainer.table_solve import SolveConfig, solve


@pytest.fixture(scope="module")
def small_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("table")
    solve(SolveConfig(grid=TableGridConfig(n_xy=17, n_psi=13, n_v_own=2, n_v_int=2), policy_kind="coherent"), out,
          progress=False)
    return out / "table.npz"


def _config(table, **kw):
    base = dict(table=str(table), hidden_sizes=[32, 32], total_steps=400, batch_size=512, torch_threads=1,
                checkpoint_every_s=1e9, log_every_steps=50, eval_encounters=0)
    base.update(kw)
    return DistillConfig(**base)


def test_distilled_network_has_the_tables_outputs_and_advice(small_table, tmp_path):
    weights = distill(_config(small_table), tmp_path / "d", progress=False)
    net = QNetworkPolicy.from_file(weights)
    table = ScoreTablePolicy.from_file(small_table)
    assert net.output_space.kind == table.output_space.kind == "coherent"
    assert net.metadata["training"]["method"] == "distillation"
    assert (tmp_path / "d" / "weights.onnx").is_file() and len(list((tmp_path / "d").glob("weights.mode_*.nnet"))) == 10
    states = EncounterModel().random_states(4000, np.random.default_rng(1))
    err = np.abs(net.values(states) - table.values(states))
    assert np.sqrt((err ** 2).mean()) < 0.5 * table.values(states).std()  # learned, not noise
    agree = (Advisor(net, 0.0).decide(states, INITIAL_MODE)[0] == Advisor(table, 0.0).decide(states, INITIAL_MODE)[0])
    assert agree.mean() > 0.8


def test_a_distillation_is_its_config_and_thread_count_bit_for_bit(small_table, tmp_path):
    # the same config gives the same bits, and the weights file names the thread count: the
    # bits depend on it (measured on the shipped table: 1 and 2 threads give different networks)
    runs = [distill(_config(small_table, total_steps=40), tmp_path / f"d{i}", progress=False) for i in range(2)]
    first, second = (torch.load(w, map_location="cpu", weights_only=True) for w in runs)
    assert all(torch.equal(first["state_dict"][k], second["state_dict"][k]) for k in first["state_dict"])
    assert first["training"]["torch_threads"] == 1


def test_killed_distillation_resumes_exactly(small_table, tmp_path, monkeypatch):
    config = _config(small_table, total_steps=60, checkpoint_every_s=0.0)
    full = distill(config, tmp_path / "full", progress=False)
    real, calls = distill_module.sample_states, {"n": 0}

    def killed_after_25(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 25:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(distill_module, "sample_states", killed_after_25)
    with pytest.raises(KeyboardInterrupt):
        distill(config, tmp_path / "killed", progress=False)
    monkeypatch.setattr(distill_module, "sample_states", real)
    resumed = distill(config, tmp_path / "killed", resume=True, progress=False)
    a = torch.load(full, weights_only=True)["state_dict"]
    b = torch.load(resumed, weights_only=True)["state_dict"]
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0)
    steps = [int(line.split(",")[0]) for line in (tmp_path / "killed" / "distill_log.csv").read_text().splitlines()[1:]]
    assert steps == sorted(set(steps))  # the log has no step twice after the resume
    full_steps = [int(line.split(",")[0]) for line in (tmp_path / "full" / "distill_log.csv").read_text().splitlines()[1:]]
    assert steps == full_steps  # and the same steps as the run that was never killed
    assert torch.load(resumed, weights_only=True)["training"]["steps"] == config.total_steps


def test_the_weights_file_records_the_checksum_of_its_first_steps(small_table, tmp_path):
    # what a guard of a re-made default checks: a run stopped after the
    # first steps gives the checksum the full run recorded; another seed gives another
    config = _config(small_table, total_steps=distill_module.FIRST_STEPS + 30)
    weights = distill(config, tmp_path / "full", progress=False)
    recorded = torch.load(weights, map_location="cpu", weights_only=True)["training"]
    assert recorded["first_steps"]["steps"] == distill_module.FIRST_STEPS
    assert distill(config, tmp_path / "first", progress=False, first_steps_only=True) == recorded["first_steps"]["sha256"]
    other = distill(_config(small_table, total_steps=config.total_steps, seed=1), tmp_path / "seed1", progress=False,
                    first_steps_only=True)
    assert other != recorded["first_steps"]["sha256"]
    assert len(recorded["table_codes_sha256"]) == 64


def test_the_seam_share_draws_head_on_states_and_none_keeps_the_stream():
    """seam_fraction draws that share of a batch, from its near share, within seam_width_rad
    of psi = +-180 deg on both sides; 0 (the shipped recipe) draws what it always drew."""
    from acas_dqn_ros.core.actions import PSI, RANGE
    from acas_dqn_ros.core.config import EncounterModelConfig

    model = EncounterModel(EncounterModelConfig())
    plain = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5))
    same = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.0, 0.3)
    np.testing.assert_array_equal(plain, same)
    seam = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3)
    head_on = seam[:400]
    assert (np.abs(head_on[:, PSI]) >= np.pi - 0.3).all() and (head_on[:, RANGE] <= 1500.0).all()
    assert 150 < (head_on[:, PSI] > 0).sum() < 250  # both sides of the seam
    np.testing.assert_array_equal(seam[400:, [RANGE]][:1600], plain[400:2000, [RANGE]])
    with pytest.raises(ValueError, match="seam_fraction"):
        DistillConfig(near_fraction=0.2, seam_fraction=0.3)


def test_the_decision_term_is_the_advisors_choice_in_every_mode():
    """The decision term compares Q(s, p, .) = rewards[p] + G(s, column[p]) of every mode, as the
    advisor decides: zero for the table's own outputs and for outputs shifted by a constant (the
    same advisories), positive where the best advisory differs, and its agreement counts it."""
    from acas_dqn_ros.core.advisor import NUM_MODES, output_space

    space = output_space("coherent")
    term = distill_module.DecisionTerm(space, 0.1)
    rng = np.random.default_rng(3)
    table_outputs = torch.from_numpy(rng.normal(0.0, 1.0, (64, NUM_MODES)).astype(np.float32))
    q_table = term.q(table_outputs)
    assert q_table.shape == (64, NUM_MODES, 6)
    expected = space.q_from_values(table_outputs.numpy(), 3)
    np.testing.assert_allclose(q_table[:, 3].numpy(), expected, rtol=1e-6, atol=1e-6)
    assert float(term.loss(q_table, q_table)) == pytest.approx(0.0, abs=1e-6)
    assert float(term.loss(term.q(table_outputs + 5.0), q_table)) == pytest.approx(0.0, abs=1e-5)
    assert term.agreement(term.q(table_outputs + 5.0), q_table) == 1.0
    flipped = term.q(-table_outputs)
    assert float(term.loss(flipped, q_table)) > 1.0 and term.agreement(flipped, q_table) < 0.6


def test_a_distillation_with_the_decision_term_learns_the_tables_choices(small_table, tmp_path):
    """The decision term changes the run (weight 0 is the plain fit, bit for bit the recipe of
    before: tests/trainer/test_shipped_remake.py) and agrees with the table far better;
    the log records both figures."""
    import csv
    plain = distill(_config(small_table), tmp_path / "plain", progress=False)
    decided = distill(_config(small_table, decision_loss_weight=1.0, decision_temperature_q=0.1), tmp_path / "dec",
                      progress=False)
    first, second = (torch.load(w, map_location="cpu", weights_only=True)["state_dict"] for w in (plain, decided))
    assert not all(torch.equal(first[k], second[k]) for k in first)
    rows = {name: list(csv.DictReader(open(tmp_path / name / "distill_log.csv"))) for name in ("plain", "dec")}
    assert {"decision_kl", "agreement", "rmse"} <= set(rows["plain"][-1])
    last = {name: float(r[-1]["agreement"]) for name, r in rows.items()}
    assert last["dec"] > last["plain"] + 0.1  # 0.70 against 0.48 (seeded: the same every run)
    with pytest.raises(ValueError, match="decision_loss_weight"):
        DistillConfig(decision_loss_weight=-1.0)


@pytest.fixture(scope="module")
def kind_solve(tmp_path_factory):
    """A small solve over the intruder's kind: its folder holds the mixed table and each kind's."""
    from acas_dqn_ros.core.config import EncounterModelConfig

    out = tmp_path_factory.mktemp("kinds")
    solve(SolveConfig(grid=TableGridConfig(n_xy=17, n_psi=13, n_v_own=2, n_v_int=2), policy_kind="coherent",
                      model=EncounterModelConfig(intruder_bank_noise_deg=10.0), straight_intruder_share=0.3,
                      tolerance=1e-5), out, progress=False)
    return out


def test_a_kind_solve_distills_into_one_network_of_both_kinds(kind_solve, tmp_path):
    """The folder of a solve over the kind gives one weights file whose two kinds' outputs fit
    each kind's table (each better than the other kind's), with the solve's prior, periodic
    angle inputs when asked, and the belief the policy mixes them with."""
    weights = distill(_config(kind_solve, periodic_angles=True, total_steps=800, hidden_sizes=[64, 64], decision_loss_weight=1.0,
                              decision_temperature_q=0.1), tmp_path / "k", progress=False)
    policy = QNetworkPolicy.from_file(weights)
    assert policy.network.n_kinds == 2 and policy.network.periodic_inputs == (1, 2)
    assert policy.kind_belief.config.prior_straight == 0.3
    meta = torch.load(weights, map_location="cpu", weights_only=True)
    assert meta["kinds"]["names"] == ["straight", "turning"] and len(meta["kinds"]["tables_codes_sha256"]) == 2
    states = EncounterModel(policy.model_config).random_states(3000, np.random.default_rng(2))
    straight = ScoreTablePolicy.from_file(kind_solve / "kind_straight" / "table.npz").values(states)
    turning = ScoreTablePolicy.from_file(kind_solve / "kind_turning" / "table.npz").values(states)
    assert np.abs(straight - turning).mean() > 0.05  # the kinds differ, so the test can tell them apart

    def rmse(a, b):
        return float(np.sqrt(((a - b) ** 2).mean()))

    as_straight = policy.values(states, kind_share=np.ones(len(states)))
    as_turning = policy.values(states, kind_share=np.zeros(len(states)))
    assert rmse(as_straight, straight) < 0.8 * rmse(as_straight, turning)  # 0.26 against 0.42
    assert rmse(as_turning, turning) < 0.8 * rmse(as_turning, straight)  # 0.21 against 0.43
    # what the belief acts on, the difference between the kinds, is learned
    corr = np.corrcoef((as_straight - as_turning).ravel(), (straight - turning).ravel())[0, 1]
    assert corr > 0.7  # 0.85 (seeded)
    assert (tmp_path / "k" / "weights.onnx").is_file()


def test_a_folder_that_is_no_kind_solve_is_refused(small_table, tmp_path):
    with pytest.raises(ValueError, match="kind_straight"):
        distill(_config(small_table.parent), tmp_path / "d", progress=False)


def test_the_behind_share_draws_intruders_behind_and_none_keeps_the_stream():
    """behind_fraction draws that share of a batch, from its near share after the seam rows,
    with the bearing within behind_width_rad of +-180 deg on both sides; 0 keeps the draws."""
    from acas_dqn_ros.core.actions import RANGE, THETA

    model = EncounterModel()
    plain = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3)
    same = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3, 0.0, 0.2)
    np.testing.assert_array_equal(plain, same)
    drawn = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3, 0.1, 0.2)
    behind = drawn[400:800]
    assert (np.abs(behind[:, THETA]) >= np.pi - 0.2).all() and (behind[:, RANGE] <= 1500.0).all()
    assert 150 < (behind[:, THETA] > 0).sum() < 250  # both sides
    np.testing.assert_array_equal(drawn[:400], plain[:400])  # the seam rows are those of before
    with pytest.raises(ValueError, match="behind_fraction"):
        DistillConfig(near_fraction=0.3, seam_fraction=0.2, behind_fraction=0.2)
    # behind_psi_width_rad: the behind rows on nearly the ownship's heading (overtaking); the
    # bearings are those drawn without it, and pi (the default) keeps the stream
    from acas_dqn_ros.core.actions import PSI

    np.testing.assert_array_equal(drawn, distill_module.sample_states(
        model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3, 0.1, 0.2, np.pi))
    same_heading = distill_module.sample_states(model, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.1, 0.3, 0.1,
                                                0.2, 0.4)
    np.testing.assert_array_equal(same_heading[:, THETA], drawn[:, THETA])
    assert (np.abs(same_heading[400:800, PSI]) <= 0.4).all() and (np.abs(drawn[400:800, PSI]) > 0.4).any()
    np.testing.assert_array_equal(same_heading[800:], drawn[800:])
    with pytest.raises(ValueError, match="behind_psi_width_rad"):
        DistillConfig(behind_psi_width_rad=0.0)


def test_the_speed_margin_draws_speeds_beyond_the_envelope_and_none_keeps_the_stream():
    """speed_margin_mps draws both speeds that far beyond the envelope on each side, never below
    0, and nothing else changes in range, bearing and heading; 0 keeps the draws of before."""
    import dataclasses

    from acas_dqn_ros.core.actions import V_INT, V_OWN
    from acas_dqn_ros.core.config import EncounterModelConfig

    model = EncounterModel()
    args = (model, 4000, 0.5, 1500.0)
    plain = distill_module.sample_states(*args, np.random.default_rng(5), 0.1, 0.3)
    np.testing.assert_array_equal(plain, distill_module.sample_states(
        *args, np.random.default_rng(5), 0.1, 0.3, 0.0, 0.3, np.pi, 0.0))
    wide = distill_module.sample_states(*args, np.random.default_rng(5), 0.1, 0.3, 0.0, 0.3, np.pi, 1.5)
    for column in (V_OWN, V_INT):
        lo, hi = model.state_low[column], model.state_high[column]
        assert lo - 1.5 <= wide[:, column].min() < lo and hi < wide[:, column].max() <= hi + 1.5
        beyond = ((wide[:, column] < lo) | (wide[:, column] > hi)).mean()
        assert 0.15 < beyond < 0.35  # 3 of the 13 m/s drawn lie beyond
    assert (plain[:, V_OWN] >= model.state_low[V_OWN]).all()
    slow = EncounterModel(dataclasses.replace(EncounterModelConfig(), intruder_speed_min_mps=0.0,
                                              intruder_speed_max_mps=10.0))
    drawn = distill_module.sample_states(slow, 4000, 0.5, 1500.0, np.random.default_rng(5), 0.0, 0.3, 0.0, 0.3,
                                         np.pi, 1.5)
    assert drawn[:, V_INT].min() >= 0.0 and drawn[:, V_INT].max() > 10.0
    with pytest.raises(ValueError, match="speed_margin_mps"):
        DistillConfig(speed_margin_mps=-1.0)


def test_the_depth_weight_fits_the_deep_values_closer(small_table, tmp_path):
    """value_depth_weight weighs each state's errors by the depth of its table values: the
    deepest tenth of the states (close to a threat) is fitted closer than by the plain
    regression, with the same seed and draws."""
    plain = QNetworkPolicy.from_file(distill(_config(small_table), tmp_path / "plain", progress=False))
    deep = QNetworkPolicy.from_file(distill(_config(small_table, value_depth_weight=0.5), tmp_path / "deep",
                                            progress=False))
    table = ScoreTablePolicy.from_file(small_table)
    states = EncounterModel().random_states(20000, np.random.default_rng(3))
    target = table.values(states)
    deepest = target.mean(axis=1) <= np.quantile(target.mean(axis=1), 0.1)

    def rmse(policy, rows):
        return float(np.sqrt(((policy.values(states[rows]) - target[rows]) ** 2).mean()))

    assert rmse(deep, deepest) < rmse(plain, deepest)
    with pytest.raises(ValueError, match="value_depth_weight"):
        DistillConfig(value_depth_weight=-0.1)


def test_the_centred_error_ignores_a_common_level_per_kind():
    target = torch.tensor([[1.0, 2.0, 3.0, -5.0, -6.0, -4.0]])
    shifted = target + torch.tensor([[7.0, 7.0, 7.0, -2.0, -2.0, -2.0]])  # each kind's level moved
    assert float(distill_module.centred_mse(shifted, target, n_kinds=2)) == pytest.approx(0.0, abs=1e-6)
    swapped = target[:, [1, 0, 2, 3, 4, 5]]  # a difference within the first kind changed
    assert float(distill_module.centred_mse(swapped, target, n_kinds=2)) == pytest.approx(2.0 / 6.0)
    # one kind: the level over all outputs
    assert float(distill_module.centred_mse(target + 3.0, target, n_kinds=1)) == pytest.approx(0.0, abs=1e-6)


def test_the_differences_term_fits_the_differences_closer(small_table, tmp_path):
    """difference_loss_weight adds the centred error: the differences between the values (what
    the decision rule reads) are fitted closer than by the plain regression, with the same seed
    and draws."""
    plain = QNetworkPolicy.from_file(distill(_config(small_table), tmp_path / "plain", progress=False))
    centred = QNetworkPolicy.from_file(distill(_config(small_table, difference_loss_weight=5.0),
                                               tmp_path / "centred", progress=False))
    table = ScoreTablePolicy.from_file(small_table)
    states = EncounterModel().random_states(20000, np.random.default_rng(4))
    target = table.values(states)

    def difference_rmse(policy):
        error = policy.values(states) - target
        return float(np.sqrt(((error - error.mean(axis=1, keepdims=True)) ** 2).mean()))

    assert difference_rmse(centred) < difference_rmse(plain)
    assert centred.metadata["train_config"]["distill"]["difference_loss_weight"] == 5.0
    with pytest.raises(ValueError, match="difference_loss_weight"):
        DistillConfig(difference_loss_weight=-1.0)


def test_the_weights_file_records_the_configs_reversal_margin_and_the_fit_ignores_it(small_table, tmp_path):
    # the margin is the decision rule's, chosen with the network: recorded, flown by default,
    # and the tensors are those of a run without it
    plain = distill(_config(small_table, total_steps=40), tmp_path / "plain", progress=False)
    with_margin = distill(_config(small_table, total_steps=40, reversal_margin=0.25), tmp_path / "m", progress=False)
    a, b = (torch.load(w, map_location="cpu", weights_only=True) for w in (plain, with_margin))
    assert all(torch.equal(a["state_dict"][k], b["state_dict"][k]) for k in a["state_dict"])
    assert (a["decision_rule"], b["decision_rule"]) == ({"reversal_margin": 0.0}, {"reversal_margin": 0.25})
    assert Advisor(QNetworkPolicy.from_file(with_margin)).reversal_margin == 0.25
    with pytest.raises(ValueError, match="reversal_margin"):
        DistillConfig(table=str(small_table), reversal_margin=-1.0)


def test_a_memoryless_tables_network_refuses_a_reversal_margin(tmp_path):
    out = tmp_path / "table"
    solve(SolveConfig(grid=TableGridConfig(n_xy=9, n_psi=7, n_v_own=2, n_v_int=2), policy_kind="memoryless"), out,
          progress=False)
    with pytest.raises(ValueError, match="no advisory mode"):
        distill(_config(out / "table.npz", total_steps=5, reversal_margin=0.5), tmp_path / "d", progress=False)


def test_a_network_that_reads_the_closest_approach_inputs_distills_and_exports(small_table, tmp_path):
    weights = distill(_config(small_table, closest_approach_inputs=True), tmp_path / "ca", progress=False)
    policy = QNetworkPolicy.from_file(weights)
    assert policy.network.closest_approach and policy.network.mlp_input_dim == policy.network.input_dim + 3
    assert (tmp_path / "ca" / "weights.onnx").is_file() and len(list((tmp_path / "ca").glob("weights.mode_*.nnet"))) == 10
    table = ScoreTablePolicy.from_file(small_table)
    states = EncounterModel().random_states(4000, np.random.default_rng(1))
    err = np.abs(policy.values(states) - table.values(states))
    assert np.sqrt((err ** 2).mean()) < 0.5 * table.values(states).std()  # learned, not noise


def test_a_folded_distillation_fits_one_side_and_answers_both(small_table, tmp_path, monkeypatch):
    """mirror_fold "miss": every draw the network is fitted on has a miss >= 0 (the rest are
    mirrored before the table is looked up); the weights file records the fold, and the policy
    it gives is the table's mirror-symmetric fit on both sides; the same config without the
    fold draws the same stream unfolded."""
    from acas_dqn_ros.core.network import closest_approach_raw

    seen = []
    plain = distill_module.sample_states

    def recording(*args, **kwargs):
        states = plain(*args, **kwargs)
        seen.append(states)  # the array the distillation then folds in place
        return states

    monkeypatch.setattr(distill_module, "sample_states", recording)
    weights = distill(_config(small_table, mirror_fold="miss"), tmp_path / "f", progress=False)
    drawn = np.concatenate(seen)
    assert (closest_approach_raw(drawn)[1] >= 0).all()
    policy = QNetworkPolicy.from_file(weights)
    assert policy.network.mirror_fold == "miss"
    meta = torch.load(weights, map_location="cpu", weights_only=True)
    assert meta["architecture"]["mirror_fold"] == {"by": "miss", "output_mirror": list(policy.output_space.mirror)}
    table = ScoreTablePolicy.from_file(small_table)
    states = EncounterModel().random_states(4000, np.random.default_rng(1))
    miss = closest_approach_raw(states)[1]
    for side in (miss > 0, miss < 0):  # learned on both sides, though fitted on one
        err = policy.values(states[side]) - table.values(states[side])
        assert np.sqrt((err ** 2).mean()) < 0.5 * table.values(states[side]).std()
    with pytest.raises(ValueError, match="mirror_fold"):
        DistillConfig(mirror_fold="bearing")
