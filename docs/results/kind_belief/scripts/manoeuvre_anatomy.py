"""Where a belief over the intruder's kind loses against manoeuvring intruders: the NMACs that
one policy lets through and another does not, on the same encounters and noise, by geometry
class, by when the intruder's first deliberate turn starts against the first alert, and by the
belief at that turn.
Run: .venv/bin/python docs/results/kind_belief/scripts/manoeuvre_anatomy.py A B [N] [SEED]
(A, B as acas-eval takes them; default 30,000 conflicts of seed 999, track seen 3 periods)."""
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import COC, PSI, V_INT
from acas_dqn_ros.core.encounter_sets import default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.intruders import default_intruder_models
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.rollouts import fly
from acas_trainer.evaluate_cli import load_advisor


def geometry(psi):
    a = np.abs(psi)
    return np.where(a < np.pi / 4, "overtaking", np.where(a > 3 * np.pi / 4, "head_on", "crossing"))


def main(a: str, b: str, n: int = 30000, seed: int = 999) -> None:
    advisors = [load_advisor(Path(p)) for p in (a, b)]
    model = EncounterModel(advisors[0].model_config)
    cfg = default_sets(n, seed, flat=True, track_history_periods=3)[0]
    world = world_model(cfg, model)
    enc = make_encounter_set(cfg, world)
    intruder = {m.name: m for m in default_intruder_models()}["manoeuvre"]
    banks = enc.intruder_banks(intruder)  # (N, T) true bank, deliberate turns at +-turn_bank_deg
    turning = np.abs(banks) > intruder.turns.turn_bank_deg / 2
    first_turn = np.where(turning.any(axis=1), turning.argmax(axis=1), -1)
    v_int = enc.initial_states[:, V_INT]
    belief_model = advisors[1].kind_belief  # B's belief, as the rollout updates it
    share = belief_model.after_periods(world.intruder_turn_rad(enc.history_banks(intruder), v_int[:, None]), v_int)
    beliefs = [share]
    for t in range(banks.shape[1] - 1):
        share = belief_model.update(share, world.intruder_turn_rad(banks[:, t], v_int), v_int)
        beliefs.append(share)
    beliefs = np.stack(beliefs, axis=1)
    nmac = {}
    first_alert = {}
    for adv in advisors:
        r = fly(adv, world, enc, intruder)
        nmac[adv.name] = r.min_separation_m < world.config.nmac_m
        alerted = r.actions != COC
        first_alert[adv.name] = np.where(alerted.any(axis=0), alerted.argmax(axis=0), -1)
    na, nb = (nmac[x.name] for x in advisors)
    geo = geometry(enc.initial_states[:, PSI])
    print(f"{n} conflicts, manoeuvring intruder; NMACs {advisors[0].name} {na.sum()}, {advisors[1].name} {nb.sum()}")
    for label, rows in ((f"only {advisors[1].name}", nb & ~na), (f"only {advisors[0].name}", na & ~nb),
                        ("both", na & nb)):
        idx = np.flatnonzero(rows)
        fa = first_alert[advisors[1].name][idx]
        ft = first_turn[idx]
        when = Counter(np.where(ft < 0, "no turn", np.where(fa < 0, "turn, no alert", np.where(
            ft < fa, "turn before alert", np.where(ft == fa, "turn at alert", "turn after alert")))).tolist())
        at_turn = np.array([beliefs[i, t] for i, t in zip(idx, ft) if t >= 0])
        print(f"  {label}: {len(idx)}; geometry {dict(Counter(geo[idx].tolist()))}; {dict(when)}; "
              f"belief just before the first turn: median {np.median(at_turn) if len(at_turn) else float('nan'):.2f}, "
              f"> 0.8 in {(at_turn > 0.8).sum()} of {len(at_turn)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(int(x) for x in sys.argv[3:5]))
