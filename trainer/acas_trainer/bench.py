"""acas-bench: throughput figures of the trainer, the simulator and the evaluator.

Prints trainer updates/s for the shipped paper-variant network and the paper's Table 1 network, successor samples/s of the
encounter model, and closed-loop evaluator encounters/s. A benchmark, not a test: it
asserts nothing, it measures and prints.
"""
from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import torch
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import QNetworkPolicy

from .config import TrainConfig, load_yaml
from .dqn import QLearner, SampleGenerator
from .replay_memory import ReplayMemory

REPO = Path(__file__).resolve().parents[2]


def bench_trainer(config: TrainConfig, n_updates: int) -> float:
    """Updates/s of the full training iteration: new samples, batch draw, gradient step."""
    rng = np.random.default_rng(0)
    model = EncounterModel(config.model)
    learner = QLearner(config, model, torch.device("cpu"))
    replay = ReplayMemory(max(20_000, config.batch_size), config.n_successors, model.input_dim)
    gen = SampleGenerator(model, config.samples_per_update, config.n_successors, rng)
    while len(replay) < 10_000:
        replay.store(*gen.generate(learner, rng, random_actions=True))
    learner.samples = config.replay_initial_samples  # past the random phase: greedy actions cost a forward pass
    for _ in range(5):
        replay.store(*gen.generate(learner, rng))
        learner.train_step(*replay.batch(replay.sample_indices(config.batch_size, rng)))
    start = time.perf_counter()
    for _ in range(n_updates):
        replay.store(*gen.generate(learner, rng))
        learner.train_step(*replay.batch(replay.sample_indices(config.batch_size, rng)))
    return n_updates / (time.perf_counter() - start)


def bench_simulator(n_states: int = 100_000, k: int = 16, repeats: int = 5) -> float:
    model = EncounterModel()
    rng = np.random.default_rng(0)
    states = model.random_states(n_states, rng)
    actions = rng.integers(0, 6, n_states)
    start = time.perf_counter()
    for _ in range(repeats):
        model.sample_successors(states, actions, k, rng)
    return repeats * n_states * k / (time.perf_counter() - start)


def bench_evaluator(weights: Path, n_encounters: int, vertical: bool = False) -> tuple[float, float]:
    """Encounters per second of one policy on one set; vertical: the vertically converging set
    in 3-D (the vertical profile drawn, tau read every period, the cylinder measured)."""
    from acas_dqn_ros.core.intruders import IntruderModel

    policy = QNetworkPolicy.from_file(weights)
    model = EncounterModel(policy.model_config)
    cfg = EncounterSetConfig("vertical_conflict", n_encounters, 1, vertical="converging") if vertical else \
        EncounterSetConfig("conflict", n_encounters, 1)
    enc = make_encounter_set(cfg, model)
    start = time.perf_counter()
    profile = enc.vertical_profile(IntruderModel(), model) if vertical else None
    simulate(Advisor(policy), model, enc.initial_states, enc.noise, vertical=profile)
    elapsed = time.perf_counter() - start
    return n_encounters / elapsed, elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--weights", type=Path, default=None, help="weights for the evaluator (default: shipped)")
    parser.add_argument("--updates", type=int, default=200, help="timed updates per network")
    parser.add_argument("--encounters", type=int, default=100_000, help="encounters for the evaluator figure")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args(argv)
    from acas_dqn_ros.core.policy import default_weights_path

    weights = args.weights or default_weights_path()
    figures = {"machine": f"{platform.machine()}, {torch.get_num_threads()} torch threads, "
                          f"{platform.python_implementation()} {platform.python_version()}, torch {torch.__version__}"}
    for preset in ("paper", "paper_table1"):
        cfg = TrainConfig.from_dict(load_yaml(REPO / "config" / "train" / f"{preset}.yaml"))
        n = args.updates if preset == "paper" else max(args.updates // 4, 20)
        rate = bench_trainer(cfg, n)
        figures[f"trainer_{preset}_updates_per_s"] = round(rate, 1)
        print(f"trainer, {preset} network {cfg.hidden_sizes}, batch {cfg.batch_size} x {cfg.n_successors} "
              f"successors: {rate:,.1f} updates/s")
    rate = bench_simulator()
    figures["simulator_successors_per_s"] = round(rate)
    print(f"simulator: {rate:,.0f} successor samples/s")
    rate, elapsed = bench_evaluator(weights, args.encounters)
    figures["evaluator_encounters_per_s"] = round(rate)
    figures["evaluator_100k_s"] = round(elapsed * 100_000 / args.encounters, 2)
    print(f"evaluator ({weights.name}): {rate:,.0f} encounters/s; {args.encounters:,} encounters in {elapsed:.2f} s")
    rate, elapsed = bench_evaluator(weights, args.encounters, vertical=True)
    figures["evaluator_3d_encounters_per_s"] = round(rate)
    figures["evaluator_3d_100k_s"] = round(elapsed * 100_000 / args.encounters, 2)
    print(f"evaluator in 3-D ({weights.name}, vertically converging set): {rate:,.0f} encounters/s; "
          f"{args.encounters:,} encounters in {elapsed:.2f} s")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
