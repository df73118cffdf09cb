"""The advisory mode, its transition, the coherence costs and the one decision rule."""
import numpy as np
import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES, COC, STRAIGHT
from acas_dqn_ros.core.advisor import (
    INITIAL_MODE,
    MODE_ADVISORY,
    MODE_NAMES,
    MODE_SENSE,
    NEXT_MODE,
    NUM_MODES,
    SENSE_LEFT,
    SENSE_NONE,
    SENSE_RIGHT,
    Advisor,
    CoherenceCosts,
    mode_by_name,
    mode_of,
    online_costs,
    policy_reversal_margin,
    output_space,
)
from acas_dqn_ros.core.config import EncounterModelConfig

A = {n: i for i, n in enumerate(ACTION_NAMES)}


def test_ten_modes_cover_advisory_and_last_sense():
    assert NUM_MODES == 10 and len(set(MODE_NAMES)) == 10
    assert MODE_NAMES[INITIAL_MODE] == "COC/none"
    for a in (A["RIGHT_20"], A["RIGHT_10"], A["LEFT_10"], A["LEFT_20"]):
        sense = SENSE_LEFT if a > STRAIGHT else SENSE_RIGHT
        # a turn implies its sense, whatever sense comes with it
        assert {int(mode_of(a, s)) for s in (-1, 0, 1)} == {int(mode_of(a, sense))}
    for a in (STRAIGHT, COC):
        assert len({int(mode_of(a, s)) for s in (-1, 0, 1)}) == 3
    with pytest.raises(ValueError, match="last_sense"):
        mode_of(COC, 2)
    with pytest.raises(ValueError, match="prev_advisory"):
        mode_of(6, 0)
    assert mode_by_name("straight/LEFT") == int(mode_of(STRAIGHT, SENSE_LEFT))


def test_the_last_sense_survives_straight_and_coc():
    m = INITIAL_MODE
    for a, sense in (("LEFT_10", SENSE_LEFT), ("STRAIGHT", SENSE_LEFT), ("COC", SENSE_LEFT), ("RIGHT_20", SENSE_RIGHT),
                     ("COC", SENSE_RIGHT)):
        m = NEXT_MODE[m, A[a]]
        assert MODE_ADVISORY[m] == A[a] and MODE_SENSE[m] == sense


def test_coherence_rewards_price_each_change():
    c = CoherenceCosts(reversal=1.0, alert_onset=0.5, strengthen=0.01, weaken=0.005, coc_reward=0.03)
    r = c.reward_table()
    m = {n: i for i, n in enumerate(MODE_NAMES)}
    assert r[m["COC/none"], A["LEFT_10"]] == pytest.approx(-0.5)  # onset
    assert r[m["COC/left"], A["RIGHT_10"]] == pytest.approx(-1.5)  # onset against the last sense: reversal too
    assert r[m["LEFT_10"], A["RIGHT_20"]] == pytest.approx(-1.0)  # reversal
    assert r[m["STRAIGHT/left"], A["RIGHT_10"]] == pytest.approx(-1.0)  # a reversal through STRAIGHT
    assert r[m["LEFT_10"], A["LEFT_20"]] == pytest.approx(-0.01)  # strengthen
    assert r[m["STRAIGHT/none"], A["LEFT_10"]] == pytest.approx(-0.01)
    assert r[m["LEFT_20"], A["LEFT_10"]] == pytest.approx(-0.005)  # weaken
    assert r[m["LEFT_10"], A["LEFT_10"]] == 0.0  # keeping the advisory is free
    assert np.all(r[:, COC] == pytest.approx(0.03))
    with pytest.raises(ValueError, match="reversal"):
        CoherenceCosts(reversal=-1.0)
    with pytest.raises(ValueError, match="unknown"):
        CoherenceCosts.from_dict({"reversals": 1.0})


class TablePolicy:
    """Outputs fixed per call: values[i] for the i-th state."""

    def __init__(self, values, kind):
        self.values_ = np.asarray(values, dtype=np.float64)
        self.output_space = output_space(kind)
        self.model_config = EncounterModelConfig()
        self.name = kind

    def values(self, states):
        return np.broadcast_to(self.values_, (len(np.asarray(states).reshape(-1, 5)), self.values_.shape[-1]))


def test_memoryless_advisor_is_argmax_with_the_coc_margin():
    q = np.array([0.0, 0.1, 0.2, 0.3, 0.35, 0.3])
    s = np.array([[1000.0, 0.5, 3.0, 15.0, 15.0]])
    assert Advisor(TablePolicy(q, "memoryless"), 0.0).decide(s, INITIAL_MODE)[0][0] == A["LEFT_20"]
    assert Advisor(TablePolicy(q, "memoryless"), 0.08).decide(s, INITIAL_MODE)[0][0] == COC
    assert Advisor(TablePolicy(q, "memoryless")).coc_margin == 0.08  # the node's default for the kind


@pytest.mark.parametrize("reversal_margin", [0.0, 0.7])
def test_coherent_advisor_adds_costs_once_for_several_intruders(reversal_margin):
    g = np.linspace(-1.0, -0.1, NUM_MODES)
    policy = TablePolicy(g, "coherent")
    advisor = Advisor(policy, 0.0, reversal_margin=reversal_margin)
    space = advisor.space
    one = np.array([[1000.0, 0.5, 3.0, 15.0, 15.0]])
    for mode in range(NUM_MODES):
        online = online_costs(0.0, reversal_margin)[mode]
        code, next_mode, q = advisor.decide(one, mode)
        code_f, next_f, q_f = advisor.decide_fused(one, mode)
        assert code[0] == code_f and next_mode[0] == next_f
        np.testing.assert_allclose(q[0], q_f)
        np.testing.assert_allclose(q_f, space.rewards[mode] + g[space.column[mode]] + online)
        _, _, q_two = advisor.decide_fused(np.repeat(one, 2, axis=0), mode, "max_sum")
        np.testing.assert_allclose(q_two, space.rewards[mode] + 2 * g[space.column[mode]] + online)
        many = np.repeat(one, 80, axis=0)  # beyond FUSED_ROWS_UP_TO: the array path, the same costs
        np.testing.assert_allclose(advisor.decide_fused(many, mode)[2], space.rewards[mode] + 80 * g[space.column[mode]]
                                   + online)


def test_the_reversal_margin_charges_only_a_turn_against_the_last_sense():
    m = {n: i for i, n in enumerate(MODE_NAMES)}
    costs = online_costs(0.05, 0.7)
    assert costs[m["LEFT_10"], A["RIGHT_20"]] == pytest.approx(-0.7)
    assert costs[m["STRAIGHT/left"], A["RIGHT_10"]] == pytest.approx(-0.7)  # through STRAIGHT
    assert costs[m["COC/right"], A["LEFT_20"]] == pytest.approx(-0.7)  # and through COC
    assert costs[m["LEFT_10"], A["LEFT_20"]] == 0.0 and costs[m["LEFT_10"], A["STRAIGHT"]] == 0.0
    assert (costs[m["COC/none"], :COC] == 0.0).all() and (costs[m["STRAIGHT/none"], :COC] == 0.0).all()
    assert np.all(costs[:, COC] == pytest.approx(0.05))
    # the margin is on top of the policy's own reversal cost, where that cost is charged
    against = costs[:, :COC] < 0
    assert (CoherenceCosts().reward_table()[:, :COC][against] <= -1.0).all()
    g = np.zeros(NUM_MODES)
    g[m["RIGHT_10"]] = 1.5  # turning right is worth 1.5 against the policy's reversal cost of 1
    one = np.array([[1000.0, 0.5, 3.0, 15.0, 15.0]])
    assert Advisor(TablePolicy(g, "coherent"), 0.0, reversal_margin=0.0).decide(one, m["LEFT_10"])[0][0] == A["RIGHT_10"]
    assert Advisor(TablePolicy(g, "coherent"), 0.0, reversal_margin=1.0).decide(one, m["LEFT_10"])[0][0] != A["RIGHT_10"]
    assert Advisor(TablePolicy(g, "coherent"), 0.0).reversal_margin == 0.0  # the default: none
    with pytest.raises(ValueError, match="reversal_margin must be >= 0"):
        Advisor(TablePolicy(g, "coherent"), 0.0, reversal_margin=-0.1)
    with pytest.raises(ValueError, match="memoryless policy has no advisory mode"):
        Advisor(TablePolicy(np.zeros(6), "memoryless"), 0.0, reversal_margin=0.5)
    assert Advisor(TablePolicy(np.zeros(6), "memoryless")).reversal_margin == 0.0


def test_out_of_range_gives_coc_and_resets_the_mode():
    advisor = Advisor(TablePolicy(np.zeros(NUM_MODES), "coherent"), 0.0)
    far = np.array([[3500.0, 0.0, 3.0, 15.0, 15.0], [np.nan, 0.0, 0.0, 15.0, 15.0]])
    codes, modes, _ = advisor.decide(far, int(mode_of(A["LEFT_10"], SENSE_LEFT)))
    assert (codes == COC).all() and (modes == INITIAL_MODE).all()
    assert advisor.decide_fused(far, 3) == (COC, INITIAL_MODE, None)
    assert MODE_SENSE[INITIAL_MODE] == SENSE_NONE


@pytest.mark.parametrize("variant", ["coherent", "paper"])
def test_the_small_batch_forward_pass_is_the_networks(variant):
    """An advisory cycle's few states go through numpy, the evaluator's many through torch:
    the same values to float32 rounding, and the same advisories."""
    import torch

    from acas_dqn_ros.core.model import EncounterModel
    from acas_dqn_ros.core.policy import SMALL_BATCH, QNetworkPolicy, default_weights_path

    policy = QNetworkPolicy.from_file(default_weights_path(variant))
    model = EncounterModel(policy.model_config)
    x = model.random_inputs(SMALL_BATCH, np.random.default_rng(0))
    states, tau = x[:, :5], (x[:, 5] if x.shape[1] > 5 else None)
    small = policy.values(states, tau)
    with torch.inference_mode():
        full = np.concatenate([x, np.zeros((len(x), 0))], axis=1).astype(np.float32)
        if policy.network.input_dim > 5:
            from acas_dqn_ros.core.vertical import policy_tau_s
            full[:, 5] = policy_tau_s(tau, policy.model_config.tau_max_s)
        torch_values = policy.network(torch.as_tensor(full[:, :policy.network.input_dim])).numpy().astype(np.float64)
    if policy.network.n_kinds == 2:  # a network of both intruder kinds: its values at the prior's mixture
        torch_values = policy._mix(torch_values, None)
    assert np.allclose(small, torch_values, rtol=1e-5, atol=1e-5)
    big = policy.values(np.repeat(states, 2, axis=0), None if tau is None else np.repeat(tau, 2))[::2]  # torch path
    assert (np.argmax(big, axis=1) == np.argmax(small, axis=1)).mean() > 0.999


def _fused_both_ways(advisor, states, mode, fusion, tau, monkeypatch):
    import acas_dqn_ros.core.advisor as advisor_module

    rows = advisor.decide_fused(states, mode, fusion, tau)
    with monkeypatch.context() as m:
        m.setattr(advisor_module, "FUSED_ROWS_UP_TO", -1)  # the array path for any number of intruders
        arrays = advisor.decide_fused(states, mode, fusion, tau)
    return rows, arrays


@pytest.mark.parametrize("which", ["default with bands", "paper", "coherent table"])
def test_the_per_row_fused_decision_is_the_array_one_bit_for_bit(which, monkeypatch):
    """An advisory cycle's few intruders are gated, banded and clipped per row in Python
    (decide_fused_rows), many with arrays: the same code, mode and fused Q, bit for bit,
    over states inside and outside every band, range, speed and vertical horizon."""
    from acas_dqn_ros.core.policy import (
        default_policy_path,
        default_table_path,
        default_weights_path,
        envelope_band_paths,
        load_policy_file,
        with_bands,
    )

    if which == "default with bands":
        bands = envelope_band_paths("coherent")
        if not all(b.exists() for b in bands):
            pytest.skip("the band tables are made by ./setup.sh")
        policy = with_bands(load_policy_file(default_policy_path("dqn", "coherent"), "dqn"), bands)
    elif which == "paper":
        policy = load_policy_file(default_weights_path("paper"), "dqn")
    else:
        path = default_table_path("coherent")
        if not path.exists():
            pytest.skip("the coherent table is made by ./setup.sh")
        policy = load_policy_file(path)
    rng = np.random.default_rng(11)
    for case in range(300):
        advisor = Advisor(policy, coc_margin=float(rng.choice([0.0, 0.05, 0.3])))
        k = int(rng.integers(1, 12))
        states = np.column_stack([rng.uniform(0, 9000, k), rng.uniform(-np.pi, np.pi, k), rng.uniform(-np.pi, np.pi, k),
                                  rng.uniform(2, 40, k), rng.choice([0.0, 5.0, 10.0, 15.0, 20.0, 60.0, 85.0, 200.0], k)
                                  + rng.uniform(-1.5, 1.5, k)])
        if case % 7 == 0:
            states[rng.integers(k), rng.integers(5)] = rng.choice([np.nan, np.inf, -np.inf])
        tau = None
        if advisor.vertical and case % 3:
            tau = rng.choice([0.0, -0.0, 5.0, 30.0, 39.0, 41.0, 80.0, np.inf, -np.inf, np.nan, -3.0], k)
            if case % 5 == 0:
                tau = float(tau[0])  # one tau for every intruder
        mode, fusion = int(rng.integers(0, NUM_MODES)), str(rng.choice(["max_sum", "max_min"]))
        with np.errstate(invalid="ignore"):
            (code, next_mode, q), (code_a, next_a, q_a) = _fused_both_ways(advisor, states, mode, fusion, tau,
                                                                          monkeypatch)
        assert (code, next_mode) == (code_a, next_a), (case, states, tau)
        if q_a is None:
            assert q is None
        else:
            assert q is not None and np.array_equal(q, q_a, equal_nan=True) and q.tobytes() == q_a.tobytes(), (case, q, q_a)


def test_a_banded_policys_reversal_margin_is_its_main_bands():
    """The margin corrects the main band's network: charged against its intruders only, in
    the array path and in a cycle's per-row path alike; a cycle that answers an intruder of
    another band flies that band's own costs."""
    from acas_dqn_ros.core.policy import BandedPolicy, default_policy_path, envelope_band_paths, load_policy_file

    main = load_policy_file(default_policy_path("dqn", "coherent"))
    bands = [load_policy_file(p, "table") for p in envelope_band_paths("coherent")]
    policy = BandedPolicy([main] + bands)
    assert Advisor(policy).reversal_margin == policy_reversal_margin(main)
    advisor = Advisor(policy, 0.0, reversal_margin=1.0)
    mode = MODE_NAMES.index("LEFT_10")
    drone = [1500.0, 0.3, 3.0, 15.0, 15.0]
    manned = [2500.0, -0.4, 2.8, 15.0, 50.0]
    rows = np.array([drone, manned])
    q = advisor.q_values(rows, mode)
    greedy = Advisor(policy, 0.0, reversal_margin=0.0).q_values(rows, mode)
    against = online_costs(0.0, 1.0)[mode] < 0
    np.testing.assert_allclose(q[0], greedy[0] + np.where(against, -1.0, 0.0))
    np.testing.assert_allclose(q[1], greedy[1])
    for path in ("rows", "array"):
        fused = (advisor.decide_fused_rows(rows.tolist(), mode) if path == "rows"
                 else advisor.decide_fused(np.repeat(rows, 40, axis=0), mode))[2]
        plain = (Advisor(policy, 0.0, reversal_margin=0.0).decide_fused_rows(rows.tolist(), mode) if path == "rows"
                 else Advisor(policy, 0.0, reversal_margin=0.0).decide_fused(np.repeat(rows, 40, axis=0), mode))[2]
        np.testing.assert_allclose(fused, plain)  # a manned intruder among them: no margin
    np.testing.assert_allclose(advisor.decide_fused_rows([drone], mode)[2],
                               Advisor(policy, 0.0, reversal_margin=0.0).decide_fused_rows([drone], mode)[2]
                               + np.where(against, -1.0, 0.0))
