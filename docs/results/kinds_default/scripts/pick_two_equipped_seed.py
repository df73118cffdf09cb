"""The two_equipped scenario's seed by its documented rule: the first seed from 0 where the
unequipped pair comes within 300 m and the equipped pair keeps 500 m, each aircraft alerting
once, with no reversal (a demonstration, not a statistic: acas-eval --intruders equipped gives
those). Flies the core's scenario runner with the node's default policy (the network and its
band tables) from acas-sim's start time, as the ROS graph flies it.
Run: .venv/bin/python docs/results/kinds_default/scripts/pick_two_equipped_seed.py [MAX_SEED]
"""
import dataclasses
import sys

import numpy as np
from acas_dqn_ros.core.actions import COC, TURN_SENSE
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import default_weights_path, envelope_band_paths, load_policy_file, with_bands
from acas_dqn_ros.core.scenario import fly_scenario, load_scenario
from acas_dqn_ros.core.timing import DEFAULT_ENCOUNTER_START_S


def onsets_and_reversals(codes) -> tuple[int, int]:
    codes = np.asarray(codes)
    alert = codes != COC
    onsets = int(alert[0]) + int((alert[1:] & ~alert[:-1]).sum())
    senses = [int(TURN_SENSE[c]) for c in codes if TURN_SENSE[c] != 0]
    return onsets, sum(a != b for a, b in zip(senses, senses[1:]))


def main() -> None:
    max_seed = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    main = load_policy_file(default_weights_path())
    policy = with_bands(main, envelope_band_paths("coherent"))
    advisor, model = Advisor(policy), EncounterModel(main.model_config)  # the sim nodes' world
    base = load_scenario("two_equipped")
    for seed in range(max_seed + 1):
        scenario = dataclasses.replace(base, seed=seed)
        alone = fly_scenario(scenario, model, None, start_time_s=DEFAULT_ENCOUNTER_START_S).min_separation_m["uav2"]
        pair = fly_scenario(scenario, model, advisor, start_time_s=DEFAULT_ENCOUNTER_START_S)
        kept = pair.min_separation_m["uav2"]
        counts = [onsets_and_reversals(c) for c in (pair.advisories, pair.intruder_advisories["uav2"])]
        ok = alone < 300.0 and kept >= 500.0 and all(o == 1 and r == 0 for o, r in counts)
        print(f"seed {seed}: unequipped {alone:.0f} m, equipped {kept:.0f} m, (onsets, reversals) uav1 {counts[0]} "
              f"uav2 {counts[1]}{'  <- picked' if ok else ''}")
        if ok:
            return
    print("no seed meets the rule")


if __name__ == "__main__":
    main()
