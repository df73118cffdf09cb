"""Closed-loop encounters as a ROS graph of separate processes (acas-sim), checked against
the core model flying the same scenario with the same noise streams.

Tolerance: the graph and the core reference must agree on the minimum separation within
1 m (the ROS monitor measures each period exactly from the states it receives, as the core
does; the advisories themselves must be identical, period by period).
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from acas_dqn_ros.core.timing import DEFAULT_ENCOUNTER_START_S
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.statistics import alert_statistics
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands
from acas_dqn_ros.core.scenario import fly_scenario, load_scenario

from .conftest import ros_env

pytestmark = pytest.mark.ros
TOLERANCE_M = 1.0
TIME_SCALE = 20.0  # the README's; acas-bench-ros measures up to 100x
START_S = DEFAULT_ENCOUNTER_START_S


def acas_sim(tmp_path, scenario, *extra):
    out = tmp_path / f"{scenario}-{'-'.join(extra) or 'equipped'}.json"
    proc = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.sim", "--scenario", scenario,
                           "--time-scale", str(TIME_SCALE), "--json", str(out), *extra], capture_output=True, text=True, timeout=300, env=ros_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(out.read_text()), proc.stdout


def reference(scenario, fusion="max_sum", equipped=True, policy_type="dqn", variant="coherent"):
    main = load_policy_file(default_policy_path(policy_type, variant), policy_type)
    bands = envelope_band_paths(variant)  # the node's envelope_bands: auto
    policy = with_bands(main, bands)
    advisor = Advisor(policy, fusion=fusion)  # the node's defaults
    # the world is the sim nodes' (the paper's model, with the scenario's world: on top)
    return fly_scenario(load_scenario(scenario), EncounterModel(main.model_config), advisor if equipped else None,
                        start_time_s=START_S)


@pytest.mark.parametrize("scenario", ["head_on", "crossing"])
def test_advisories_increase_separation_and_match_the_core_model(tmp_path, scenario):
    echo = subprocess.Popen([sys.executable, "-m", "acas_dqn_ros.tools.echo", "advisory", "--count", "3",
                             "--timeout", "120"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ros_env())
    equipped, printed = acas_sim(tmp_path, scenario)
    echo_out, echo_err = echo.communicate(timeout=120)
    assert echo.returncode == 0, echo_err
    assert echo_out.count("---") == 3 and "code:" in echo_out and "q_values:" in echo_out and "valid:" in echo_out

    unequipped, _ = acas_sim(tmp_path, scenario, "--unequipped")
    assert equipped["clean_exit"] and unequipped["clean_exit"]
    assert equipped["overall_min_separation_m"] > unequipped["overall_min_separation_m"]
    assert equipped["invalid_advisories"] == 0, [a["reason"] for a in equipped["advisories"] if not a["valid"]]
    assert equipped["alert_onsets"] >= 1
    assert "summary: scenario" in printed and "t =    0.0 s" in printed

    ref = reference(scenario)
    ref_coc = reference(scenario, equipped=False)
    assert abs(equipped["overall_min_separation_m"] - ref.overall_min_separation_m) <= TOLERANCE_M
    assert abs(unequipped["overall_min_separation_m"] - ref_coc.overall_min_separation_m) <= TOLERANCE_M
    graph_codes = [a["advisory"] for a in equipped["advisories"]][: len(ref.advisories)]
    assert graph_codes == [ACTION_NAMES[c] for c in ref.advisories]
    codes = [a["code"] for a in equipped["advisories"] if a["valid"]]
    stats = alert_statistics(codes)  # the monitor's counts are the evaluator's
    assert int(stats["onsets"][0]) == equipped["alert_onsets"] and int(stats["reversals"][0]) == equipped["reversals"]
    assert "mode " in printed
    if scenario == "head_on":  # what ./setup.sh shows a new user: one alert, no reversal
        assert equipped["alert_onsets"] == 1 and equipped["reversals"] == 0, printed


@pytest.mark.parametrize("fusion", ["max_sum", "max_min"])
def test_two_intruders_both_fusion_modes(tmp_path, fusion):
    summary, printed = acas_sim(tmp_path, "two_intruders", "--fusion", fusion)
    assert set(summary["min_separation_m"]) == {"intruder_1", "intruder_2"}
    assert summary["invalid_advisories"] == 0, [a["reason"] for a in summary["advisories"] if not a["valid"]]
    assert "vs intruder_1, intruder_2" in printed
    ref = reference("two_intruders", fusion)
    for k, v in ref.min_separation_m.items():
        assert abs(summary["min_separation_m"][k] - v) <= TOLERANCE_M


@pytest.mark.parametrize("scenario", ["overtaking", "random_conflict", "turning_intruder"])
def test_other_scenarios_run_and_match_the_core_model(tmp_path, scenario):
    summary, _ = acas_sim(tmp_path, scenario)
    ref = reference(scenario)
    assert summary["clean_exit"] and summary["invalid_advisories"] == 0
    assert abs(summary["overall_min_separation_m"] - ref.overall_min_separation_m) <= TOLERANCE_M
    assert [a["advisory"] for a in summary["advisories"]][: len(ref.advisories)] == [ACTION_NAMES[c] for c in ref.advisories]


@pytest.mark.parametrize("scenario, band", [("manned_crossing", "fast"), ("hover_in_path", "slow"),
                                            ("overtaken", None)])
def test_traffic_of_the_whole_envelope_in_the_graph_matches_the_core_model(tmp_path, scenario, band):
    """A light aircraft at 60 m/s, a hovering drone and a drone overtaking from behind: the node
    takes each (the band tables answer the first two), the graph flies what the core flies, and
    the advisories keep more separation than unequipped flight."""
    summary, printed = acas_sim(tmp_path, scenario)
    unequipped, _ = acas_sim(tmp_path, scenario, "--unequipped")
    assert summary["clean_exit"] and summary["invalid_advisories"] == 0, printed[-2000:]
    assert summary["alert_onsets"] >= 1
    if band:
        assert f"score_table_coherent_{band}.npz" in printed
    ref = reference(scenario)
    assert abs(summary["overall_min_separation_m"] - ref.overall_min_separation_m) <= TOLERANCE_M
    assert [a["advisory"] for a in summary["advisories"]][: len(ref.advisories)] == [ACTION_NAMES[c] for c in ref.advisories]
    ref_coc = reference(scenario, equipped=False)
    assert abs(unequipped["overall_min_separation_m"] - ref_coc.overall_min_separation_m) <= TOLERANCE_M
    assert summary["overall_min_separation_m"] > unequipped["overall_min_separation_m"]


@pytest.mark.parametrize("variant, file_name", [("coherent", "score_table_coherent.npz"),
                                                ("paper", "score_table_paper.npz")])
def test_score_table_in_the_same_graph(tmp_path, variant, file_name):
    """The same ROS graph flies the score-table baseline (policy_type table), both variants."""
    summary, printed = acas_sim(tmp_path, "head_on", "--policy-type", "table", "--policy-variant", variant)
    assert summary["clean_exit"] and summary["invalid_advisories"] == 0
    assert summary["alert_onsets"] >= 1 and f"table:{file_name}" in printed
    ref = reference("head_on", policy_type="table", variant=variant)
    assert abs(summary["overall_min_separation_m"] - ref.overall_min_separation_m) <= TOLERANCE_M
    assert summary["overall_min_separation_m"] > reference("head_on", equipped=False).overall_min_separation_m
    graph_codes = [a["advisory"] for a in summary["advisories"]][: len(ref.advisories)]
    assert graph_codes == [ACTION_NAMES[c] for c in ref.advisories]


def test_two_equipped_aircraft_each_in_its_namespace_match_the_core_model(tmp_path):
    """two_equipped: /uav1 and /uav2 each run ownship_dynamics, advisory_node and
    encounter_monitor, each seeing the other as its intruder; every aircraft's advisories and
    the separation are the core's (fly_scenario with equipped intruders) for the same seed,
    and unequipped the pair comes far closer."""
    summary, printed = acas_sim(tmp_path, "two_equipped")
    unequipped, _ = acas_sim(tmp_path, "two_equipped", "--unequipped")
    assert summary["clean_exit"] and unequipped["clean_exit"]
    assert set(summary["aircraft"]) == {"uav1", "uav2"}
    ref, ref_coc = reference("two_equipped"), reference("two_equipped", equipped=False)
    assert any(c != ACTION_NAMES.index("COC") for c in ref.intruder_advisories["uav2"])  # both do alert
    for aircraft_id, other, codes in (("uav1", "uav2", ref.advisories), ("uav2", "uav1", ref.intruder_advisories["uav2"])):
        own = summary["aircraft"][aircraft_id]
        assert own["invalid_advisories"] == 0, [a["reason"] for a in own["advisories"] if not a["valid"]]
        assert [a["advisory"] for a in own["advisories"]][: len(codes)] == [ACTION_NAMES[c] for c in codes]
        assert abs(own["min_separation_m"][other] - ref.min_separation_m["uav2"]) <= TOLERANCE_M
        assert f"{aircraft_id}: " in printed and f"vs {other}" in printed
        assert abs(unequipped["aircraft"][aircraft_id]["min_separation_m"][other]
                   - ref_coc.min_separation_m["uav2"]) <= TOLERANCE_M
    assert summary["overall_min_separation_m"] > 500.0 > 300.0 > unequipped["overall_min_separation_m"]


@pytest.mark.parametrize("scenario", ["overflight", "climb_through"])
def test_altitude_scenarios_match_the_core_model(tmp_path, scenario):
    """3-D: the aircraft nodes fly altitude and vertical rate, the advisory node reads tau from
    the states' position.z and vertical_speed_mps, the monitor measures the NMAC cylinder.
    overflight (150 m above, level): no alert, where the flat policy alerts; climb_through (an
    intruder climbing through the ownship's altitude at the closest approach): resolved. Both
    period by period as the core flies them."""
    summary, _ = acas_sim(tmp_path, scenario)
    ref = reference(scenario)
    assert summary["clean_exit"] and summary["invalid_advisories"] == 0
    assert [a["advisory"] for a in summary["advisories"]][: len(ref.advisories)] == [ACTION_NAMES[c] for c in ref.advisories]
    assert abs(summary["overall_min_separation_m"] - ref.overall_min_separation_m) <= TOLERANCE_M
    assert summary["nmac"] is False
    if scenario == "overflight":
        assert summary["alert_onsets"] == 0
        assert summary["min_nmac_range_m"]["intruder_1"] is None  # never within 30.48 m vertically
        assert abs(summary["min_vertical_separation_m"]["intruder_1"] - 150.0) < 1.0
    else:
        assert summary["alert_onsets"] == 1
        assert abs(summary["min_nmac_range_m"]["intruder_1"] - ref.cylinder_separation_m["intruder_1"]) <= 5.0
        assert summary["min_vertical_separation_m"]["intruder_1"] < 5.0
