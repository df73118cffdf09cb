"""The envelope (issue 26): per-aircraft limits, policies side by side by intruder speed band,
and the evaluator's traffic classes."""
from __future__ import annotations

import math

import numpy as np
import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.encounter_sets import INTRUDER_CLASSES, default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.evaluate import evaluate_policies, format_class_summary
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import BandedPolicy
from acas_dqn_ros.core.scenario import load_scenario
from acas_dqn_ros.core.weights_file import WeightsFileError

A = {n: i for i, n in enumerate(ACTION_NAMES)}


class BandPolicy:
    """Always the same advisory, over a given intruder speed band and range."""

    output_space = output_space("memoryless")
    vertical = False

    def __init__(self, action, name, v_int=(10.0, 20.0), range_max_m=3000.0, **model):
        self.action, self.name = action, name
        self.model_config = EncounterModelConfig(intruder_speed_min_mps=v_int[0], intruder_speed_max_mps=v_int[1],
                                                 range_max_m=range_max_m, **model)
        self.seen = []

    def values(self, states):
        self.seen.append(np.array(states))
        q = np.zeros((len(states), 6))
        q[:, self.action] = 1.0
        return q


def test_each_intruder_is_answered_by_its_speed_band():
    main = BandPolicy(A["LEFT_10"], "drone")
    slow = BandPolicy(A["RIGHT_10"], "slow", (0.0, 10.0))
    fast = BandPolicy(A["LEFT_20"], "fast", (20.0, 80.0), range_max_m=6500.0)
    banded = BandedPolicy([main, slow, fast])
    assert banded.model_config.intruder_speed_range_mps == (0.0, 80.0) and banded.model_config.range_max_m == 6500.0
    assert banded.model_config.own_speed_range_mps == (10.0, 20.0)
    v = np.array([0.0, 5.0, 10.0, 15.0, 20.0, 20.5, 60.0, 80.0, 81.5])
    states = np.stack([np.full(len(v), 1000.0), np.zeros(len(v)), np.full(len(v), np.pi), np.full(len(v), 15.0), v], 1)
    got = banded.values(states).argmax(axis=1)
    # the boundaries 10 and 20 m/s go to the main policy; beyond 80, the fast band (its edge)
    assert [ACTION_NAMES[c] for c in got] == ["RIGHT_10", "RIGHT_10", "LEFT_10", "LEFT_10", "LEFT_10", "LEFT_20",
                                             "LEFT_20", "LEFT_20", "LEFT_20"]
    assert fast.seen[-1][:, 4].max() == 80.0  # a band sees speeds inside its own envelope
    advisor = Advisor(banded, coc_margin=0.0)
    # the range gate is each band's: a drone at 4 km is beyond its band, a light aircraft is not
    far = np.array([[4000.0, 0.0, np.pi, 15.0, 15.0], [4000.0, 0.0, np.pi, 15.0, 60.0],
                    [4000.0, 0.0, np.pi, 15.0, 250.0]])
    codes, _, _ = advisor.decide(far, 7)
    assert [ACTION_NAMES[c] for c in codes] == ["COC", "LEFT_20", "COC"]  # a 250 m/s jet is beyond the envelope



def test_each_band_answers_the_ownship_inside_its_own_speeds():
    """The banded envelope is the bands' union for the ownship too; a band made for 10-20 m/s
    (the shipped drone band) answers a 25 m/s or an 8 m/s ownship as its edge, in the array
    path and in the per-row path of an advisory cycle alike."""
    main = BandPolicy(A["LEFT_10"], "drone")
    fast = BandPolicy(A["LEFT_20"], "fast", (20.0, 80.0), range_max_m=6600.0, own_speed_min_mps=8.0,
                      own_speed_max_mps=30.0)
    banded = BandedPolicy([main, fast])
    assert banded.model_config.own_speed_range_mps == (8.0, 30.0)
    assert [b["own_speed_mps"] for b in banded.metadata["bands"]] == [[10.0, 20.0], [8.0, 30.0]]
    advisor = Advisor(banded, coc_margin=0.0)
    for v_own in (8.0, 25.0, 31.0):
        states = np.array([[1000.0, 0.0, np.pi, v_own, 15.0], [1000.0, 0.0, np.pi, v_own, 60.0]])
        advisor.decide(states, 7)
        assert main.seen[-1][:, 3].tolist() == [min(max(v_own, 10.0), 20.0)]
        assert fast.seen[-1][:, 3].tolist() == [min(max(v_own, 8.0), 30.0)]
        advisor.decide_fused_rows(states.tolist(), 7)
        assert main.seen[-1][:, 3].tolist() == [min(max(v_own, 10.0), 20.0)]
        assert fast.seen[-1][:, 3].tolist() == [min(max(v_own, 8.0), 30.0)]

def test_bands_that_do_not_fit_together_are_refused():
    main = BandPolicy(A["LEFT_10"], "drone")
    with pytest.raises(WeightsFileError, match="must meet"):
        BandedPolicy([main, BandPolicy(A["LEFT_20"], "fast", (30.0, 80.0))])
    with pytest.raises(WeightsFileError, match="dt_s"):
        BandedPolicy([main, BandPolicy(A["LEFT_20"], "fast", (20.0, 80.0), dt_s=1.0)])


def test_an_intruder_outside_a_policys_envelope_gets_coc_inside_its_tolerance_the_edge():
    main = BandPolicy(A["LEFT_10"], "drone")
    advisor = Advisor(main, coc_margin=0.0)
    states = np.array([[1000.0, 0.0, np.pi, 15.0, v] for v in (7.9, 8.5, 21.5, 22.5)])
    codes, _, _ = advisor.decide(states, 7)
    assert [ACTION_NAMES[c] for c in codes] == ["COC", "LEFT_10", "LEFT_10", "COC"]
    assert main.seen[-1][:, 4].tolist() == [10.0, 10.0, 20.0, 20.0]  # clamped onto the envelope, as the node does


def test_traffic_classes_fly_their_speeds_in_their_own_world():
    model = EncounterModel()
    for name, traffic in INTRUDER_CLASSES.items():
        cfg = default_sets(2000, 5, flat=True, intruder_class=name)[0]
        world = world_model(cfg, model)
        assert world.config.intruder_speed_range_mps == traffic.intruder_speed_mps
        assert world.config.dt_s == model.config.dt_s and world.config.nmac_m == model.config.nmac_m
        enc = make_encounter_set(cfg, world)
        v = enc.initial_states[:, 4]
        assert traffic.intruder_speed_mps[0] <= v.min() and v.max() <= traffic.intruder_speed_mps[1]
        assert enc.initial_states[:, 0].max() <= traffic.start_range_m


def test_every_world_clips_its_speed_walk_whatever_the_policy_believes():
    """A policy whose model tapers the speed noise at the edges (speed_noise_edge_sds) is still
    flown in the evaluator's and the scenarios' world of before: its clipped walk."""
    tapered = EncounterModel(EncounterModelConfig(speed_noise_edge_sds=math.sqrt(3.0)))
    world = world_model(default_sets(100, 5, flat=True)[0], tapered)
    assert world.config.speed_noise_edge_sds == 0.0
    speeds = np.full(200_000, 20.0)
    z = np.random.default_rng(1).standard_normal(speeds.shape)
    assert world.next_speed(speeds, z, "intruder").mean() < 19.5  # the clip's pull inward
    assert tapered.next_speed(speeds, z, "intruder").tolist() == speeds.tolist()  # an edge holds
    scenario = load_scenario("overtaken")
    assert scenario.world_model(tapered).config.speed_noise_edge_sds == 0.0
    assert scenario.world_model(EncounterModel()).config == EncounterModel().config


def test_the_ownship_speeds_of_a_set_can_be_chosen_for_every_class():
    model = EncounterModel(EncounterModelConfig(own_speed_min_mps=8.0, own_speed_max_mps=30.0))
    for name in INTRUDER_CLASSES:
        cfg = default_sets(2000, 5, flat=True, intruder_class=name, own_speed_mps=(20.0, 30.0))[0]
        world = world_model(cfg, model)
        assert world.config.own_speed_range_mps == (20.0, 30.0)
        assert world.config.intruder_speed_range_mps == INTRUDER_CLASSES[name].intruder_speed_mps
        v = make_encounter_set(cfg, world).initial_states[:, 3]
        assert 20.0 <= v.min() and v.max() <= 30.0 and v.max() - v.min() > 9.0
    default = default_sets(10, 5, flat=True)[0]
    assert default.own_speed_mps is None and default.traffic.own_speed_mps == (10.0, 20.0)
    with pytest.raises(ValueError, match="own_speed_mps"):
        default_sets(10, 5, own_speed_mps=(0.0, 30.0))

def test_the_policy_of_today_gives_no_protection_against_manned_traffic_a_band_does():
    drone = BandPolicy(A["LEFT_20"], "drone")
    banded = BandedPolicy([BandPolicy(A["LEFT_20"], "drone2"), BandPolicy(A["LEFT_20"], "fast", (20.0, 80.0),
                                                                          range_max_m=9000.0)], name="banded")
    reports = {}
    for traffic in ("drone", "manned"):
        sets = default_sets(3000, 7, flat=True, intruder_class=traffic)
        reports[traffic] = evaluate_policies([Advisor(drone, coc_margin=0.0), Advisor(banded, coc_margin=0.0)],
                                             EncounterModel(), sets)
    manned = reports["manned"]["policies"]
    assert manned["drone"]["conflict"]["alert_rate"] == 0.0 and manned["drone"]["conflict"]["nmac_risk_ratio"] == 1.0
    assert manned["banded"]["conflict"]["alert_rate"] == 1.0
    drone_figures = reports["drone"]["policies"]
    assert drone_figures["drone"]["conflict"] == drone_figures["banded"]["conflict"]  # same answers in the band
    text = format_class_summary(reports)
    assert "manned (intruder 30-80 m/s)" in text and "worst geometry NMAC RR" in text


def _shipped_default_with_bands():
    from acas_dqn_ros.core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands

    bands = envelope_band_paths("coherent")
    if not all(b.exists() for b in bands):
        pytest.skip("the band tables are made by ./setup.sh")
    return with_bands(load_policy_file(default_policy_path("dqn", "coherent"), "dqn"), bands)


@pytest.mark.parametrize("own_speed_mps", [8.0, 12.0, 20.0, 25.0, 30.0])
def test_the_shipped_default_answers_an_ownship_of_8_to_30_mps(own_speed_mps):
    """Issue 26's ownship envelope: a fixed-wing drone at 25-30 m/s and a slow one at 8 m/s get
    the policy's answer, not an invalid advisory; a drone, a hovering drone and a light aircraft
    head-on 25 s from contact get an alert, and the same traffic far aside gets COC."""
    policy = _shipped_default_with_bands()
    assert policy.model_config.own_speed_range_mps == (8.0, 30.0)
    assert policy.model_config.accepted_speed_range("ownship") == (6.0, 32.0)
    advisor = Advisor(policy)
    for v_int in (0.0, 15.0, 60.0):
        closing = own_speed_mps + v_int
        ahead = np.array([[25.0 * closing, 0.0, np.pi, own_speed_mps, v_int]])
        if v_int == 0.0:
            ahead[0, 2] = 0.0  # hovering: its heading does not matter
        code, _, _ = advisor.decide(ahead, INITIAL_MODE)
        assert ACTION_NAMES[int(code[0])] != "COC", (own_speed_mps, v_int)
        aside = np.array([[2500.0, np.pi / 2, 0.0, own_speed_mps, v_int]])
        code, _, _ = advisor.decide(aside, INITIAL_MODE)
        assert ACTION_NAMES[int(code[0])] == "COC", (own_speed_mps, v_int)
