"""How often a distilled network picks its table's advisory: on fresh states of the distillation's
own draw, on near states (range < 1,500 m), and on near overtaking states (|psi| < 45 deg, the
intruder behind: |theta| > 90 deg), each over every mode; and the decisive share (pairs where
the table's best advisory leads the second by more than 0.05 Q).
Run: .venv/bin/python docs/results/decision_distill/scripts/fidelity.py TABLE.npz NETWORK.pt ...
"""
import sys

import numpy as np
import torch
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import load_policy_file
from acas_dqn_ros.core.table import load_table
from acas_trainer.distill import DecisionTerm


def main(table_path: str, networks: list[str], n: int = 100_000, seed: int = 7) -> None:
    table = load_table(table_path)
    model = EncounterModel(table.model_config)
    rng = np.random.default_rng(seed)
    states = model.random_states(n, rng)
    near = states.copy()
    near[:, 0] = rng.uniform(0.0, 1500.0, n)
    behind = near.copy()
    behind[:, 2] = rng.uniform(-np.pi / 4, np.pi / 4, n)
    behind[:, 1] = np.where(rng.random(n) < 0.5, 1, -1) * rng.uniform(np.pi / 2, np.pi, n)
    tau = np.zeros(n) if model.config.vertical else None
    space = table.output_space
    term = DecisionTerm(space, 1.0)  # Q of every mode, as the advisor builds it

    def q_all_modes(outputs):
        return term.q(torch.from_numpy(np.asarray(outputs, dtype=np.float32))).numpy()

    sets = {"box": states, "near": near, "near behind": behind}
    q_table = {k: q_all_modes(table.lookup(s, tau) if tau is not None else table.lookup(s)) for k, s in sets.items()}
    for path in networks:
        policy = load_policy_file(path)
        row = []
        for k, s in sets.items():
            qt = q_table[k]
            qn = q_all_modes(np.asarray(policy.values(s, tau) if tau is not None else policy.values(s)))
            agree = qn.argmax(-1) == qt.argmax(-1)
            srt = np.sort(qt, axis=-1)
            decisive = (srt[..., -1] - srt[..., -2]) > 0.05
            row.append(f"{k}: {agree.mean():.4f} (decisive {agree[decisive].mean():.4f})")
        print(f"{path}: " + "; ".join(row))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
