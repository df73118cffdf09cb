"""How long past the straight-line closest approach an evaluator must fly (issue 26): the
default flies 50,000 conflicts (closing from 5 or 1 m/s) for 400 s past the latest closest
approach on one noise draw; the NMACs are counted by when they happen, so each cut-off is
read off the same encounters and noise.
Run: .venv/bin/python docs/results/overtaking/scripts/nmac_time_after_cpa.py
"""
import numpy as np

from acas_dqn_ros.core.actions import IS_ALERT
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set
from acas_dqn_ros.core.model import EncounterModel, segment_min_distance
from acas_dqn_ros.core.policy import default_weights_path, load_policy_file
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.world import world_tracks


def main() -> None:
    policy = load_policy_file(default_weights_path("coherent"))
    model, advisor = EncounterModel(policy.model_config), Advisor(policy)
    dt = model.config.dt_s
    for floor in (5.0, 1.0):
        cfg = EncounterSetConfig("conflict", 50_000, 12345, min_closing_mps=floor, post_cpa_s=400.0)
        enc = make_encounter_set(cfg, model)
        r = simulate(advisor, model, enc.initial_states, enc.noise, record=True)
        own, intruder = world_tracks(r.states, dt)
        d = intruder - own  # world frame: each period's relative path is the straight segment between these
        seg = segment_min_distance(d[:-1, :, 0], d[:-1, :, 1], d[1:, :, 0] - d[:-1, :, 0], d[1:, :, 1] - d[:-1, :, 1])
        nmac = seg < model.config.nmac_m
        hit = nmac.any(axis=0)
        first = nmac.argmax(axis=0)[hit]
        after_cpa_s = (first + 1) * dt - cfg.t_cpa_max_s
        cuts = {c: int((after_cpa_s <= c).sum()) for c in (40, 80, 120, 160, 200, 300, 400)}
        alerted = sum(IS_ALERT[r.actions[:k, i]].any() for k, i in zip(first, np.flatnonzero(hit)))
        print(f"floor {floor:g} m/s: {int(hit.sum())} NMACs ({alerted} after an alert), by time past the latest "
              f"closest approach: {cuts}")


if __name__ == "__main__":
    main()
