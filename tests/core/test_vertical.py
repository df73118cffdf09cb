"""The vertical side: tau, the cylinder separation, vertical manoeuvres, tau-layered tables,
the altitude-aware decision rule, the 3-D evaluator sets and scenarios."""
from __future__ import annotations

import math

import numpy as np
import pytest
from acas_dqn_ros.core.actions import COC, IS_ALERT
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.cycle import AdvisoryCycle, StateReport
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set
from acas_dqn_ros.core.intruders import IntruderModel
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.statistics import summarize
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import CocPolicy
from acas_dqn_ros.core.table import ScoreTablePolicy, TableGridConfig
from acas_dqn_ros.core.timing import PeriodClock
from acas_dqn_ros.core.vertical import VerticalManoeuvres, vertical_tau_one_s, vertical_tau_s, window_min_distance
from acas_dqn_ros.core.world import VerticalPlan


def test_tau_is_the_time_to_vertical_closeness():
    h = np.array([0.0, 20.0, 100.0, 100.0, -100.0, -100.0, 100.0, np.nan])
    vz_own = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0])
    vz_int = np.array([0.0, 5.0, -2.0, 2.0, 2.0, 0.0, 2.0, 0.0])
    tau = vertical_tau_s(h, vz_own, vz_int, 30.0)
    # close now (either way it moves); converging 70 m at 2 m/s; diverging; climbing up to it from
    # below at 2 m/s; the ownship descending away from one below; same rates; altitude unknown
    assert tau.tolist() == [0.0, 0.0, 35.0, math.inf, 35.0, math.inf, math.inf, 0.0]


def test_the_cycles_scalar_tau_is_the_vectorized_one_bit_for_bit():
    # the advisory cycle computes tau per intruder in Python (vertical_tau_one_s, through
    # Advisor.tau_s); the evaluator's batches use vertical_tau_s: they must agree exactly
    rng = np.random.default_rng(11)
    special = [0.0, -0.0, 30.48, -30.48, 30.5, np.nan, np.inf, -np.inf, 1e-300]
    h = np.concatenate([rng.uniform(-400, 400, 5000), rng.choice(special, 2000)])
    vz_own = np.concatenate([rng.uniform(-10, 10, 5000), rng.choice(special + [2.0, -3.0], 2000)])
    vz_int = np.concatenate([rng.uniform(-10, 10, 5000), rng.choice(special + [2.0, -3.0], 2000)])
    with np.errstate(invalid="ignore"):
        want = vertical_tau_s(h, vz_own, vz_int, 30.48)
    got = np.array([vertical_tau_one_s(a, b, c, 30.48) for a, b, c in zip(h.tolist(), vz_own.tolist(), vz_int.tolist())])
    np.testing.assert_array_equal(got, want)
    assert (np.signbit(got) == np.signbit(want)).all()


def test_window_min_distance_matches_dense_sampling():
    rng = np.random.default_rng(3)
    n = 400
    x0, y0 = rng.uniform(-800, 800, (2, n))
    dx, dy = rng.uniform(-300, 300, (2, n))
    h0, dh = rng.uniform(-80, 80, n), rng.uniform(-60, 60, n)
    got = window_min_distance(x0, y0, dx, dy, h0, dh, 30.0)
    s = np.linspace(0.0, 1.0, 20001)[None, :]
    inside = np.abs(h0[:, None] + dh[:, None] * s) < 30.0
    dist = np.where(inside, np.hypot(x0[:, None] + s * dx[:, None], y0[:, None] + s * dy[:, None]), np.inf)
    expected = dist.min(axis=1)
    finite = np.isfinite(expected)
    assert np.array_equal(np.isfinite(got), finite) or np.sum(np.isfinite(got) != finite) <= 2  # grazing cases
    both = finite & np.isfinite(got)
    assert np.max(np.abs(got[both] - expected[both])) < 0.2


def test_vertical_manoeuvres_start_hold_and_level_off():
    rule = VerticalManoeuvres(rate_noise_mps=0.0, change_prob=1.0, rate_mps=2.0, periods=1.0)
    planned, remaining = np.array([0.0, 3.0]), np.zeros(2, dtype=np.int64)
    u = np.array([[0.0, 0.0], [0.9, 0.9], [0.5, 0.5]])
    rate, planned, remaining = rule.step_rate(planned, remaining, u, np.zeros(2))
    assert rate.tolist() == [2.0, 0.0]  # the level one climbs, the climbing one levels off
    no_change = np.array([[1.0, 1.0], [0.9, 0.9], [0.5, 0.5]])
    rate, planned, remaining = rule.step_rate(planned, remaining, no_change, np.zeros(2))
    assert rate.tolist() == [0.0, 0.0]  # its one-period climb is over; the other stays level
    plan = VerticalPlan(-2.0, level_off_m=45.0)
    assert plan.rate_for_period(60.0, 5.0) == -2.0 and plan.rate_for_period(48.0, 5.0) == pytest.approx(-0.6)
    assert plan.rate_for_period(45.0, 5.0) == 0.0


def _tiny_solve(tmp_path, tau_max_s):
    from acas_trainer.table_solve import SolveConfig, solve

    cfg = SolveConfig(policy_kind="coherent", grid=TableGridConfig(n_xy=9, n_psi=7, n_v_own=2, n_v_int=2),
                      model=EncounterModelConfig(tau_max_s=tau_max_s), tolerance=1e-4)
    out = tmp_path / f"tau{tau_max_s:g}"
    solve(cfg, out, progress=False)
    return ScoreTablePolicy.from_file(out / "table.npz")


def test_tau_layer_zero_is_the_flat_table_and_far_layers_prefer_coc(tmp_path):
    flat, layered = _tiny_solve(tmp_path, 0.0), _tiny_solve(tmp_path, 40.0)
    assert layered.table.q_values.shape[0] == 5 and list(layered.table.tau_layers_s) == [0, 10, 20, 30, 40]
    np.testing.assert_allclose(layered.table.q_values[0], flat.table.q_values, atol=1e-3)
    states = np.array([[900.0, 0.0, np.pi, 15.0, 15.0], [1500.0, 0.3, -2.5, 12.0, 18.0]])
    np.testing.assert_allclose(layered.values(states, 0.0), flat.values(states), atol=1e-3)
    # linear in tau between stored layers
    mid = layered.values(states, 5.0)
    np.testing.assert_allclose(mid, 0.5 * (layered.values(states, 0.0) + layered.values(states, 10.0)), atol=1e-6)
    # a conflict 40 s away vertically costs less than one now: the separation penalty is later
    assert np.all(layered.values(states, 40.0).max(axis=1) > layered.values(states, 0.0).max(axis=1))


@pytest.fixture(scope="module")
def shipped_table():
    from acas_dqn_ros.core.policy import default_table_path

    return ScoreTablePolicy.from_file(default_table_path())


def test_altitude_aware_advisor_answers_only_intruders_within_its_vertical_horizon(tmp_path, shipped_table):
    layered = shipped_table
    advisor = Advisor(layered)
    head_on = np.array([[700.0, 0.0, np.pi, 15.0, 15.0]] * 3)
    tau = advisor.tau_s(np.array([0.0, 150.0, np.nan]), np.zeros(3), np.zeros(3))
    assert tau.tolist() == [0.0, math.inf, 0.0]  # co-altitude, overflight, altitude unknown
    codes, modes, _ = advisor.decide(head_on, INITIAL_MODE, tau)
    assert IS_ALERT[codes[0]] and codes[1] == COC and modes[1] == INITIAL_MODE
    assert codes[2] == codes[0]
    code, _, q = advisor.decide_fused(head_on[1:2], INITIAL_MODE, tau_s=tau[1:2])
    assert code == COC and q is None
    flat = Advisor(_tiny_solve(tmp_path, 0.0))
    assert flat.tau_s(np.array([150.0]), np.zeros(1), np.zeros(1)) is None


def test_the_cycle_reads_altitude_and_says_which_intruders_are_assumed_co_altitude(shipped_table):
    layered = shipped_table
    cycle = AdvisoryCycle(Advisor(layered), PeriodClock(5.0))
    t = 10.0
    cycle.offer_ownship(StateReport("ownship", t, "map", 0.0, 0.0, 0.0, 15.0, 100.0, 0.0), t)
    cycle.offer_intruder(StateReport("above", t, "map", 700.0, 0.0, math.pi, 15.0, 250.0, 0.0), t)
    cycle.offer_intruder(StateReport("unknown", t, "map", 700.0, 30.0, math.pi, 15.0, math.nan, math.nan, True), t)
    result = cycle.step(t)
    assert result.valid and result.intruder_ids == ("above", "unknown")
    assert result.tau_s == (math.inf, 0.0) and result.co_altitude_assumed == ("unknown",)
    assert IS_ALERT[result.code]  # the unknown one is answered as co-altitude
    cycle.offer_ownship(StateReport("ownship", t + 5, "map", 75.0, 0.0, 0.0, 15.0, math.nan, 0.0), t + 5)
    result = cycle.step(t + 6)  # incomplete (the state was refused): runs after max_wait_s
    assert not result.valid and "non-finite position.z" in result.reason


def test_a_flat_set_flies_as_before_and_a_separated_set_has_no_nmac():
    model = EncounterModel()
    cfg = EncounterSetConfig("conflict", 3000, 5, vertical_rate_noise_mps=0.0)
    enc = make_encounter_set(cfg, model)
    coc = Advisor(CocPolicy(model.config))
    flat = simulate(coc, model, enc.initial_states, enc.noise)
    co_alt = simulate(coc, model, enc.initial_states, enc.noise, vertical=enc.vertical_profile(IntruderModel(), model))
    np.testing.assert_allclose(co_alt.min_separation_m, flat.min_separation_m)
    np.testing.assert_allclose(co_alt.min_horizontal_m, flat.min_separation_m)
    sep_cfg = EncounterSetConfig("vertically_separated", 3000, 5, role="nuisance", vertical="separated")
    enc_sep = make_encounter_set(sep_cfg, model)
    h, _, _ = enc_sep.vertical_profile(IntruderModel(), model)
    assert np.all(np.abs(h) > 40.0) and np.mean((np.abs(h) >= 60.0) & (np.abs(h) <= 300.0)) > 0.999
    rollout = simulate(coc, model, enc_sep.initial_states, enc_sep.noise,
                       vertical=enc_sep.vertical_profile(IntruderModel(), model))
    assert summarize(rollout, model)["p_nmac"] == 0.0
    np.testing.assert_array_equal(enc_sep.initial_states, enc.initial_states)  # the same horizontal conflicts


def test_converging_set_meets_within_30_m_at_closest_approach():
    model = EncounterModel()
    cfg = EncounterSetConfig("vertical_conflict", 2000, 9, vertical="converging", vertical_rate_noise_mps=0.0)
    enc = make_encounter_set(cfg, model)
    h, vz_own, vz_int = enc.vertical_profile(IntruderModel(), model)
    t_cpa_periods = enc.t_cpa_s / model.config.dt_s
    lo = np.floor(t_cpa_periods).astype(int)
    frac = t_cpa_periods - lo
    h_cpa = h[np.arange(len(lo)), lo] * (1 - frac) + h[np.arange(len(lo)), lo + 1] * frac
    assert np.all(np.abs(h_cpa) <= cfg.h_cpa_max_m + 1e-6)
    assert np.all(np.abs(vz_int - vz_own) >= 0.99)


def test_altitude_scenarios_with_the_shipped_default():
    from acas_dqn_ros.core.policy import default_policy_path, load_policy_file
    from acas_dqn_ros.core.scenario import fly_scenario, load_scenario

    policy = load_policy_file(default_policy_path())
    assert policy.vertical, "the shipped default is the altitude-aware policy"
    advisor, model = Advisor(policy), EncounterModel(policy.model_config)
    alerts = {}
    for name in ("overflight", "level_off_above", "no_altitude_intruder", "climb_through", "descending_head_on"):
        result = fly_scenario(load_scenario(name), model, advisor, start_time_s=10.0)
        alerts[name] = int(IS_ALERT[np.array(result.advisories)].sum())
        assert min(result.cylinder_separation_m.values()) > model.config.nmac_m, name
    assert alerts["overflight"] == 0 and alerts["level_off_above"] == 0
    assert alerts["no_altitude_intruder"] > 0 and alerts["climb_through"] > 0 and alerts["descending_head_on"] > 0
    unequipped = fly_scenario(load_scenario("climb_through"), model, None, start_time_s=10.0)
    assert min(unequipped.cylinder_separation_m.values()) < model.config.nmac_m  # a real vertical conflict


def test_q_learning_successors_count_down_tau_and_penalize_only_when_vertically_close():
    model = EncounterModel(EncounterModelConfig(tau_max_s=40.0))
    flat = EncounterModel(EncounterModelConfig())
    rng = np.random.default_rng(0)
    states = flat.random_states(200, rng)
    actions = rng.integers(0, 6, 200)
    for tau, share in ((0.0, 1.0), (2.5, 0.5), (5.0, 0.0), (30.0, 0.0)):
        inputs = np.column_stack([states, np.full(200, tau)])
        nxt, rewards, terminal = model.sample_input_successors(inputs, actions, 4, np.random.default_rng(1))
        ref_nxt, ref_rewards, ref_terminal = flat.sample_successors(states, actions, 4, np.random.default_rng(1))
        np.testing.assert_allclose(nxt[..., :5], ref_nxt)
        np.testing.assert_array_equal(terminal, ref_terminal)
        assert np.all(nxt[..., 5] == max(tau - 5.0, 0.0))
        action_only = flat.action_reward(np.broadcast_to(actions[:, None], rewards.shape))
        np.testing.assert_allclose(rewards, action_only + share * (ref_rewards - action_only), atol=1e-12)
    inputs = model.random_inputs(5000, rng)
    assert inputs.shape == (5000, 6) and 0.25 < np.mean(inputs[:, 5] == 0.0) < 0.35 and inputs[:, 5].max() <= 40.0


def test_world_intruders_follow_the_vertical_manoeuvre_rule():
    """A world-frame intruder (scenarios, intruder_sim) with vertical manoeuvres: with a change
    every period its planned 3 m/s climb levels off at once, then each period starts a new
    one-period 2 m/s climb or descent; its altitude integrates the rates it flew."""
    from acas_dqn_ros.core.world import Kinematics, StraightFlyer

    model = EncounterModel()
    intruder = IntruderModel("v", "straight", vertical_change_prob=1.0, vertical_rate_mps=2.0, vertical_periods=1.0)
    flyer = StraightFlyer(model, Kinematics(0.0, 0.0, 0.0, 0.0, 15.0, 100.0), np.random.default_rng(4), intruder,
                          VerticalPlan(3.0))
    rates, z = [], 100.0
    for _ in range(6):
        rates.append(flyer.state.vz_mps)
        z += flyer.state.vz_mps * model.config.dt_s
        flyer.end_period()
        assert flyer.state.z_m == pytest.approx(z)
    assert [abs(r) for r in rates] == [0.0] + [2.0] * 5 and len(set(rates[1:])) == 2  # both senses


@pytest.mark.parametrize("h, vo, vi", [((60.0, 120.0), (-1.0, 1.0), (-3.0, -2.0)), ((-300.0, -100.0), (-2.0, 0.0), (1.0, 4.0)),
                                       ((50.0, 90.0), (0.0, 2.0), (-1.0, 3.0)), ((-20.0, 20.0), (0.0, 1.0), (0.0, 1.0))])
def test_the_tau_interval_of_a_box_brackets_tau_over_the_box(h, vo, vi):
    from acas_dqn_ros.core.vertical import vertical_tau_interval_s

    rng = np.random.default_rng(0)
    samples = vertical_tau_s(rng.uniform(*h, 20000), rng.uniform(*vo, 20000), rng.uniform(*vi, 20000), 30.48)
    lo, hi = vertical_tau_interval_s(h, vo, vi, 30.48)
    assert lo <= samples.min() + 1e-9 and samples.max() <= hi + 1e-9
    corners = [vertical_tau_s(a, b, c, 30.48) for a in h for b in vo for c in vi]
    assert lo == pytest.approx(min(corners)) or lo == 0.0
