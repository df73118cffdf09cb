"""A study: does a network that also reads the encounter's straight-line time to the closest
approach, the signed miss of the relative track and the closing speed fit the pit of a slow
overtake that the shipped inputs (range, angles, speeds) leave 4-5 units too shallow?

The three features are not piecewise linear in the state, so such a network is not a plain
ReLU MLP over its inputs: the NNet exports and the verifier cannot read it, and the weights
file's architecture does not describe it. This script therefore distills, saves and flies it
itself (the shipped code is unchanged): `distill` with its network class swapped, its exports
skipped, and the network loaded back here.

Run: .venv/bin/python docs/results/time_coordinates/scripts/time_features.py distill CONFIG OUT
     .venv/bin/python docs/results/time_coordinates/scripts/time_features.py behind OUT/weights.pt
     .venv/bin/python docs/results/time_coordinates/scripts/time_features.py tuning OUT/weights.pt [BASELINE.pt]
     .venv/bin/python docs/results/time_coordinates/scripts/time_features.py values OUT/weights.pt [OUT2/weights.pt ...]
(values: each kind's values behind as docs/results/difference_fit/scripts/values_behind.py prints them)
"""
import sys
from pathlib import Path

import numpy as np
import torch
from torch import nn
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
from acas_dqn_ros.core.intruders import default_intruder_models
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_dqn_ros.core.weights_file import model_config_of
from acas_trainer import distill as distill_module
from acas_trainer.evaluate_cli import load_advisor

T_CPA_SCALE_S = 60.0
MISS_SCALE_M = 1000.0
CLOSING_SCALE_MPS = 40.0
N_EXTRA = 3


def time_features(state: torch.Tensor) -> torch.Tensor:
    """(N, 3): the straight-line time to the closest approach (0 if diverging; clipped at 2 x
    60 s) / 60 s, the signed miss of the relative track line (clipped at +-1.5 km) / 1 km, and
    the closing speed / 40 m/s, from raw states (R, theta, psi, v_own, v_int, ...)."""
    r, theta, psi, v_own, v_int = (state[:, i] for i in range(5))
    px, py = r * torch.cos(theta), r * torch.sin(theta)
    vx, vy = v_int * torch.cos(psi) - v_own, v_int * torch.sin(psi)
    vv = vx * vx + vy * vy + 1e-3
    dot = px * vx + py * vy
    t_cpa = torch.clamp(-dot / vv, 0.0, 2.0 * T_CPA_SCALE_S) / T_CPA_SCALE_S
    line_miss = torch.clamp((px * vy - py * vx) / torch.sqrt(vv), -1.5 * MISS_SCALE_M, 1.5 * MISS_SCALE_M) / MISS_SCALE_M
    closing = -dot / torch.clamp(r, min=1.0) / CLOSING_SCALE_MPS
    return torch.stack([t_cpa, line_miss, closing], dim=1)


class TimeFeatureNetwork(QNetwork):
    """The shipped QNetwork with the three time features beside its inputs."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        first = self.layers[0]
        self.layers[0] = nn.Linear(first.in_features + N_EXTRA, first.out_features)

    def features(self, state: torch.Tensor) -> torch.Tensor:
        return torch.cat([super().features(state), time_features(state)], dim=1)


class TimeFeaturePolicy(QNetworkPolicy):
    def _small_batch_values(self, x: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return self.network(torch.as_tensor(x)).numpy().astype(np.float64)


def load(path: str, name: str = "time_features") -> Advisor:
    payload = torch.load(path, map_location="cpu", weights_only=True)
    arch, norm = payload["architecture"], payload["normalization"]
    net = TimeFeatureNetwork(arch["hidden_sizes"], norm["mean"], norm["range"], int(arch["n_outputs"]),
                             int(arch["input_dim"]), [1, 2] if arch.get("periodic_inputs") else [],
                             int(arch.get("n_kinds", 1)), arch.get("kind_prior"))
    net.load_state_dict(payload["state_dict"])
    meta = {k: v for k, v in payload.items() if k != "state_dict"}
    from acas_dqn_ros.core.policy import output_space_from_metadata
    policy = TimeFeaturePolicy(net.eval(), model_config_of(meta), name, meta,
                               output_space_from_metadata(meta["outputs"], path))
    return Advisor(policy)


def do_distill(config_path: str, out: str, **overrides) -> None:
    import yaml
    from acas_trainer.distill import DistillConfig
    fields = {**yaml.safe_load(Path(config_path).read_text()), "eval_encounters": 0, **overrides}
    config = DistillConfig(**fields)
    distill_module.QNetwork = TimeFeatureNetwork
    distill_module.export_all = lambda weights: None  # no NNet / ONNX for such a network
    print(distill_module.distill(config, Path(out)))


def behind(path: str) -> None:
    advisor = load(path)
    sys.path.insert(0, "docs/results/envelope/scripts")
    from noise_free_behind import fly_behind
    fly_behind(advisor)


def tuning(path: str, baseline: str | None) -> None:
    advisors = [load(path)] + ([load_advisor(Path(baseline))] if baseline else [])
    model = EncounterModel(advisors[0].model_config)
    sets = default_sets(30_000, 999, flat=True, track_history_periods=3)
    intruders = [m for m in default_intruder_models() if m.name in ("straight", "random_turn_10deg", "manoeuvre")]
    report = evaluate_policies(advisors, model, sets, intruders)
    print(format_report(report))
    n = sets[0].n_encounters
    for name, per_model in report["intruder_models"].items():
        counts = ", ".join(f"{p} {round(f['conflict']['p_nmac'] * n)}" for p, f in per_model["policies"].items())
        pairs = "; ".join(f"{k}: {v['only_a']} / {v['only_b']} discordant, p = {v['p_value']:.3f}"
                          for k, v in per_model["paired_nmac"].items())
        print(f"NMACs against {name}: {counts}" + (f" ({pairs})" if pairs else ""))


def values(paths: list[str]) -> None:
    sys.path.insert(0, "docs/results/difference_fit/scripts")
    from values_behind import show
    show([load_advisor(Path("runs/table_coherent")), load_advisor(Path("acas_dqn_ros/acas_dqn_ros/weights/acas_dqn_coherent.pt"))]
         + [load(p, f"time_features:{Path(p).parent.name}") for p in paths])


if __name__ == "__main__":
    verb = sys.argv[1]
    {"values": lambda: values(sys.argv[2:]), "distill": lambda: do_distill(sys.argv[2], sys.argv[3]), "behind": lambda: behind(sys.argv[2]),
     "tuning": lambda: tuning(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)}[verb]()
