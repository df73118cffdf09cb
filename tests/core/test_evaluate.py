"""Encounter sets, closed-loop simulation and the alert metrics on known inputs."""
import numpy as np
import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES, COC
from acas_dqn_ros.core.advisor import Advisor, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set
from acas_dqn_ros.core.evaluate import evaluate_policies
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.statistics import alert_statistics
from acas_dqn_ros.core.world import world_tracks
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import CocPolicy

A = {n: i for i, n in enumerate(ACTION_NAMES)}


class ConstantPolicy:
    output_space = output_space("memoryless")

    def __init__(self, action, name):
        self.action, self.name = action, name
        self.model_config = EncounterModelConfig()

    def values(self, states):
        q = np.zeros((len(states), 6))
        q[:, self.action] = 1.0
        return q


def constant(action, name):
    return Advisor(ConstantPolicy(action, name), coc_margin=0.0)


def straight_line_cpa(states):
    r, th, psi, vo, vi = states.T
    p = np.stack([r * np.cos(th), r * np.sin(th)], 1)
    v = np.stack([vi * np.cos(psi) - vo, vi * np.sin(psi)], 1)
    t = -(p * v).sum(1) / (v * v).sum(1)
    return t, np.linalg.norm(p + v * t[:, None], axis=1)


def test_conflict_geometry_matches_its_config():
    model = EncounterModel()
    cfg = EncounterSetConfig("c", 2000, 1, t_cpa_min_s=40, t_cpa_max_s=80, miss_min_m=0, miss_max_m=150)
    enc = make_encounter_set(cfg, model)
    t, miss = straight_line_cpa(enc.initial_states)
    np.testing.assert_allclose(t, enc.t_cpa_s, rtol=1e-9)
    np.testing.assert_allclose(miss, enc.miss_m, atol=1e-6)
    assert t.min() >= 40 and t.max() <= 80 and miss.max() <= 150
    assert enc.initial_states[:, 0].max() <= 3000
    assert enc.n_steps == (80 + cfg.post_cpa_s) / 5


def test_sets_are_reproducible_from_their_seed():
    model = EncounterModel()
    a = make_encounter_set(EncounterSetConfig("c", 100, 9), model)
    b = make_encounter_set(EncounterSetConfig("c", 100, 9), model)
    np.testing.assert_array_equal(a.initial_states, b.initial_states)
    np.testing.assert_array_equal(a.noise, b.noise)


def test_noise_free_straight_flight_meets_the_straight_line_cpa():
    model = EncounterModel(EncounterModelConfig(bank_noise_deg=0, speed_noise_mps=0))
    enc = make_encounter_set(EncounterSetConfig("c", 500, 2), model)
    roll = simulate(constant(A["STRAIGHT"], "straight"), model, enc.initial_states, enc.noise)
    np.testing.assert_allclose(roll.min_separation_m, enc.miss_m, atol=1e-6)


def test_alert_statistics_on_known_sequences():
    R20, R10, S, L10, L20 = (A[n] for n in ("RIGHT_20", "RIGHT_10", "STRAIGHT", "LEFT_10", "LEFT_20"))
    seqs = np.array([
        [COC, COC, COC, COC, COC, COC],  # no alert
        [COC, L10, L20, COC, L10, COC],  # two onsets, no reversal
        [COC, L10, COC, R20, COC, COC],  # left then right: reversal
        [R10, S, S, R20, S, COC],  # one onset, straight is not a reversal
    ]).T
    stats = alert_statistics(seqs)
    np.testing.assert_array_equal(stats["alerted"], [False, True, True, True])
    np.testing.assert_array_equal(stats["onsets"], [0, 2, 2, 1])
    np.testing.assert_array_equal(stats["reversal"], [False, False, True, False])
    np.testing.assert_array_equal(stats["reversals"], [0, 0, 1, 0])
    np.testing.assert_array_equal(stats["alert_periods"], [0, 3, 2, 5])


def test_paired_nmac_test_counts_discordant_encounters():
    from acas_dqn_ros.core.statistics import paired_nmac_test
    a = np.array([100.0] * 30 + [1000.0] * 70)
    b = np.array([100.0] * 5 + [1000.0] * 95)
    t = paired_nmac_test(a, b, 152.4)
    assert (t["nmac_a"], t["nmac_b"], t["only_a"], t["only_b"]) == (30, 5, 25, 0)
    assert t["significant_5pct"] and t["z"] == pytest.approx(5.0)
    same = paired_nmac_test(a, a, 152.4)
    assert same["only_a"] == same["only_b"] == 0 and not same["significant_5pct"]


def test_report_figures_are_the_simulated_outcomes_on_shared_noise():
    """Each policy's figures are its own rollout on the set's encounters and noise, and the
    risk ratio divides by the COC rollout of the same encounters."""
    model = EncounterModel()
    sets = [EncounterSetConfig("conflict", 3000, 5), EncounterSetConfig("benign", 1000, 6, miss_min_m=1500,
                                                                          miss_max_m=3000, start_inside_range=False)]
    turn, straight = constant(A["LEFT_20"], "left_20"), constant(A["STRAIGHT"], "straight")
    report = evaluate_policies([turn, straight], model, sets)
    enc = make_encounter_set(sets[0], model)
    nmac = {name: float(np.mean(simulate(adv, model, enc.initial_states, enc.noise).min_separation_m
                                < model.config.nmac_m))
            for name, adv in (("COC", Advisor(CocPolicy())), ("left_20", turn), ("straight", straight))}
    assert nmac["left_20"] != nmac["COC"] and nmac["COC"] > 0.05
    for name, p in nmac.items():
        got = report["policies"][name]["conflict"]
        assert got["p_nmac"] == pytest.approx(p)
        assert got["nmac_risk_ratio"] == pytest.approx(p / nmac["COC"])
    benign = make_encounter_set(sets[1], model)
    for name, adv in (("left_20", turn), ("straight", straight)):  # STRAIGHT is an alert too
        rate = float(np.mean(alert_statistics(simulate(adv, model, benign.initial_states, benign.noise).actions)
                             ["alerted"]))
        assert report["policies"][name]["benign"]["false_alert_rate"] == pytest.approx(rate) and rate > 0.5
    assert report["policies"]["COC"]["benign"]["false_alert_rate"] == 0.0
    paired = report["paired_nmac"]["left_20 vs straight"]
    assert (paired["nmac_a"], paired["nmac_b"]) == (round(nmac["left_20"] * 3000), round(nmac["straight"] * 3000))


class CloseRangePolicy(ConstantPolicy):
    """STRAIGHT while the intruder is within range_m, else COC: alerts on some benign encounters."""

    def __init__(self, range_m):
        super().__init__(A["STRAIGHT"], "close")
        self.range_m = range_m

    def values(self, states):
        q = np.zeros((len(states), 6))
        q[np.arange(len(states)), np.where(np.asarray(states)[:, 0] < self.range_m, A["STRAIGHT"], A["COC"])] = 1.0
        return q


def test_a_nuisance_alert_is_an_alert_where_the_unequipped_pair_keeps_clear_of_a_loss_of_separation():
    model = EncounterModel()
    benign = EncounterSetConfig("benign", 2000, 6, miss_min_m=1500, miss_max_m=3000, start_inside_range=False)
    close = Advisor(CloseRangePolicy(1000.0), coc_margin=0.0)
    figures = evaluate_policies([close], model, [benign])["policies"]
    enc = make_encounter_set(benign, model)
    coc_clear = simulate(Advisor(CocPolicy()), model, enc.initial_states, enc.noise).min_separation_m >= model.config.r_min_m
    alerted = alert_statistics(simulate(close, model, enc.initial_states, enc.noise).actions)["alerted"]
    assert 0.02 < 1.0 - coc_clear.mean() < 0.5, "the pilots' noise brings some benign pairs within r_min"
    assert figures["close"]["benign"]["coc_clear_share"] == pytest.approx(coc_clear.mean())
    assert figures["close"]["benign"]["nuisance_alert_rate"] == pytest.approx(alerted[coc_clear].mean())
    assert figures["close"]["benign"]["nuisance_alert_rate"] < figures["close"]["benign"]["false_alert_rate"]
    assert figures["COC"]["benign"]["nuisance_alert_rate"] == 0.0


def test_world_tracks_keep_the_relative_geometry():
    model = EncounterModel()
    enc = make_encounter_set(EncounterSetConfig("c", 50, 3), model)
    roll = simulate(Advisor(CocPolicy()), model, enc.initial_states, enc.noise, record=True)
    own, intr = world_tracks(roll.states, model.config.dt_s)
    np.testing.assert_allclose(np.linalg.norm(intr - own, axis=2), roll.states[:, :, 0], rtol=1e-9)
    # The intruder flies straight in the world: its heading never changes between steps.
    d = np.diff(intr, axis=0)
    heading = np.arctan2(d[..., 1], d[..., 0])
    np.testing.assert_allclose(np.cos(heading - heading[0]), 1.0, atol=1e-9)


def _shipped_advisor():
    from acas_dqn_ros.core.policy import default_weights_path, load_policy_file
    return Advisor(load_policy_file(default_weights_path("coherent")))


@pytest.mark.parametrize("intruder", ["straight", "random_turn", "manoeuvre"])
def test_the_world_frame_simulation_agrees_with_the_relative_one(intruder):
    """Unequipped intruders: the world-frame pair simulation and the relative-state one give
    the same states, advisories and separations on the same noise."""
    from acas_dqn_ros.core.intruders import IntruderModel
    from acas_dqn_ros.core.rollouts import simulate_world
    model = EncounterModel()
    enc = make_encounter_set(EncounterSetConfig("c", 400, 8), model)
    spec = IntruderModel.of(intruder, intruder, bank_noise_deg=0.0 if intruder == "straight" else 8.0,
                            **({"turn_start_prob": 0.2} if intruder == "manoeuvre" else {}))
    banks = enc.intruder_banks(spec)
    assert (np.abs(banks).max() > 5.0) == (intruder != "straight")
    advisor = _shipped_advisor()
    rel = simulate(advisor, model, enc.initial_states, enc.noise, record=True, intruder_bank_deg=banks)
    world = simulate_world(advisor, model, enc.initial_states, enc.noise, enc.intruder_normals,
                           intruder_bank_deg=banks, record=True)
    assert IS_ALERT_ANY(rel.actions)
    np.testing.assert_array_equal(world.actions, rel.actions)
    np.testing.assert_allclose(world.min_separation_m, rel.min_separation_m, rtol=1e-9, atol=1e-6)
    d = world.states[..., 1:3] - rel.states[..., 1:3]
    np.testing.assert_allclose(np.cos(d), 1.0, atol=1e-9)
    np.testing.assert_allclose(world.states[..., [0, 3, 4]], rel.states[..., [0, 3, 4]], rtol=1e-9, atol=1e-6)


def IS_ALERT_ANY(actions):
    return bool((np.asarray(actions) != COC).any())


def test_an_equipped_intruder_decides_from_its_own_view():
    """Each aircraft of an equipped pair advises on its own relative state: the intruder's
    advisories are the advisor's on the mirrored states, modes carried separately, and (a
    policy over the other aircraft's kind) its belief read from the ownship's heading changes."""
    from acas_dqn_ros.core.advisor import INITIAL_MODE
    from acas_dqn_ros.core.rollouts import intruder_view, simulate_world
    model = EncounterModel()
    enc = make_encounter_set(EncounterSetConfig("c", 300, 4), model)
    advisor = _shipped_advisor()
    pair = simulate_world(advisor, model, enc.initial_states, enc.noise, enc.intruder_normals, advisor, record=True)
    view = intruder_view(pair.states)
    np.testing.assert_allclose(intruder_view(view)[..., [0, 3, 4]], pair.states[..., [0, 3, 4]])
    np.testing.assert_allclose(np.cos(intruder_view(view)[..., 1:3] - pair.states[..., 1:3]), 1.0, atol=1e-12)
    modes = np.full(300, INITIAL_MODE)
    step = np.diff(pair.own_xy_m, axis=0)  # (T, N, 2): the ownship flies straight through each period
    own_heading = np.arctan2(step[..., 1], step[..., 0])
    own_speed = np.hypot(step[..., 0], step[..., 1]) / model.config.dt_s
    belief = advisor.kind_belief.initial(300) if advisor.kind_belief is not None else None
    for t in range(pair.actions.shape[0]):
        a, modes, _ = advisor.decide(view[t], modes, kind_share=belief)
        np.testing.assert_array_equal(pair.intruder_actions[t], a)
        if belief is not None and t + 1 < pair.actions.shape[0]:
            turn = np.angle(np.exp(1j * (own_heading[t + 1] - own_heading[t])))
            belief = advisor.kind_belief.update(belief, turn, own_speed[t])
    assert (pair.intruder_actions != COC).any()
    # the intruder, turning under its advisories, ends elsewhere than the unequipped one
    alone = simulate_world(advisor, model, enc.initial_states, enc.noise, enc.intruder_normals, record=True)
    assert np.abs(alone.intruder_xy_m[-1] - pair.intruder_xy_m[-1]).max() > 100.0


def test_manoeuvre_schedules_have_the_drawn_turns():
    from acas_dqn_ros.core.intruders import IntruderModel
    model = EncounterModel()
    enc = make_encounter_set(EncounterSetConfig("c", 20_000, 3, post_cpa_s=400.0), model)
    spec = IntruderModel.of("m", "manoeuvre", bank_noise_deg=0.0, turn_start_prob=0.1, turn_bank_deg=15.0, turn_periods=3.0)
    banks = enc.intruder_banks(spec)
    assert set(np.unique(banks)) == {-15.0, 0.0, 15.0}
    share = float(np.mean(banks[:, 20:] != 0.0))  # past the start-up, the long-run share
    assert share == pytest.approx(EncounterModelConfig(intruder_turn_start_prob=0.1).intruder_turn_model.turn_share, abs=0.01)
    assert float(np.mean(banks[:, 20:] > 0)) == pytest.approx(float(np.mean(banks[:, 20:] < 0)), abs=0.01)
    starts = (banks[:, 1:] != 0) & (banks[:, :-1] == 0)
    assert float(starts.sum() / (banks[:, :-1] == 0).sum()) == pytest.approx(0.1, abs=0.005)


def test_the_report_holds_every_intruder_model_on_the_same_encounters():
    from acas_dqn_ros.core.intruders import default_intruder_models
    model = EncounterModel()
    sets = [EncounterSetConfig("conflict", 2000, 5), EncounterSetConfig("benign", 500, 6, miss_min_m=1500,
                                                                          miss_max_m=3000, start_inside_range=False)]
    advisor = _shipped_advisor()
    models = default_intruder_models()
    report = evaluate_policies([advisor], model, sets, models)
    assert list(report["intruder_models"]) == [m.name for m in models]
    assert report["policies"] == report["intruder_models"]["straight"]["policies"]
    enc = make_encounter_set(sets[0], model)
    for spec in models[1:4]:
        roll = simulate(advisor, model, enc.initial_states, enc.noise, intruder_bank_deg=enc.intruder_banks(spec),
                        vertical=enc.vertical_profile(spec, model))
        got = report["intruder_models"][spec.name]["policies"][advisor.name]["conflict"]
        assert got["p_nmac"] == pytest.approx(float(np.mean(roll.min_separation_m < model.config.nmac_m)))
    equipped = report["intruder_models"]["equipped"]["policies"]
    assert "pair_reversal_rate" in equipped[advisor.name]["conflict"]
    # the reference against an equipped intruder is the unequipped pair (both COC): its own
    # figures differ from the straight intruder's, because a COC pilot banks at random
    assert equipped["COC"]["conflict"]["p_nmac"] != report["policies"]["COC"]["conflict"]["p_nmac"]
    assert "random_turn_10deg" in format_report_text(report)


def format_report_text(report):
    from acas_dqn_ros.core.evaluate import format_report
    return format_report(report)


def test_encounters_within_nmac_before_the_first_advisory_are_redrawn_and_counted():
    """Both aircraft fly straight through the first period whatever is advised, so an
    encounter inside the NMAC radius then is no test of a policy: it is redrawn, counted."""
    from acas_dqn_ros.core.model import segment_min_distance
    model = EncounterModel()
    dt = model.config.dt_s
    slow = make_encounter_set(EncounterSetConfig("c", 5000, 21, min_closing_mps=1.0), model)
    s = slow.initial_states
    p = s[:, 0:1] * np.stack([np.cos(s[:, 1]), np.sin(s[:, 1])], axis=1)
    v = np.stack([s[:, 4] * np.cos(s[:, 2]) - s[:, 3], s[:, 4] * np.sin(s[:, 2])], axis=1)
    first_period = segment_min_distance(p[:, 0], p[:, 1], v[:, 0] * dt, v[:, 1] * dt)
    assert first_period.min() >= model.config.nmac_m and len(s) == 5000
    assert slow.excluded_nmac_at_start > 0
    assert np.linalg.norm(v, axis=1).min() < 3.0  # slow closures are in the set
    fast = make_encounter_set(EncounterSetConfig("c", 5000, 21, min_closing_mps=5.0), model)
    assert fast.excluded_nmac_at_start == 0  # 5 m/s x 40 s: at least 175 m away through the first period
