"""acas-train: the DQN training loop (Algorithm 1), resumable from its last checkpoint."""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch
from acas_dqn_ros.core import __version__
from acas_dqn_ros.core.weights_file import save_weights
from acas_dqn_ros.core.model import EncounterModel
from tqdm import tqdm

from .config import TrainConfig, add_config_arguments, resolve_run
from .dqn import QLearner, SampleGenerator, epsilon_at
from .replay_memory import ReplayMemory
from .run_folder import RunFolder

LOG_COLUMNS = ("update", "samples", "wall_s", "train/loss", "train/q_mean", "train/target_mean",
               "train/epsilon", "perf/updates_per_s", "replay/size")


def code_version() -> str:
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"acas-dqn {__version__}" + (f" ({commit})" if commit else "")


def seed_everything(seed: int) -> np.random.Generator:
    """The one place the run is seeded: numpy's generator for the model and replay, torch
    for the network initialization."""
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


def pick_device(name: str) -> torch.device:
    if name == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("device cuda requested but torch sees no CUDA device")
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    return torch.device(name)


class RunLogger:
    """Namespaced scalars to the run's CSV log (always) and TensorBoard (when installed)."""

    def __init__(self, folder: RunFolder, resume_after: int | None):
        self._csv = folder.log("train_log.csv", list(LOG_COLUMNS), resume_after)
        try:
            from torch.utils.tensorboard import SummaryWriter
            self._tb = SummaryWriter(str(folder.path / "tensorboard"))
        except ImportError:
            self._tb = None

    def log(self, row: dict) -> None:
        self._csv.write(row)
        if self._tb is not None:
            for key, value in row.items():
                if "/" in key:
                    self._tb.add_scalar(key, value, row["update"])

    def close(self) -> None:
        self._csv.close()
        if self._tb is not None:
            self._tb.close()


FIRST_STEPS = 50
"""Gradient steps whose network a weights file records a checksum of (training.first_steps,
acas-train and acas-distill): the guard that a re-make with the code of today still follows
the run that made a policy."""


def network_sha256(network: torch.nn.Module) -> str:
    """SHA-256 of a network's parameters and buffers, by name, as stored (bit for bit)."""
    return state_dict_sha256(network.state_dict())


def state_dict_sha256(state: dict) -> str:
    """SHA-256 of a state dict's tensors, by name in its order (a weights file's state_dict
    gives its network's network_sha256)."""
    digest = hashlib.sha256()
    for name, tensor in state.items():
        digest.update(name.encode())
        digest.update(tensor.detach().contiguous().cpu().numpy().tobytes())
    return digest.hexdigest()


def _save_checkpoint(folder: RunFolder, learner: QLearner, generator: SampleGenerator, replay: ReplayMemory,
                     rng: np.random.Generator, wall_s: float, config: TrainConfig,
                     first_steps_sha256: str | None = None) -> None:
    # The replay memory goes to a file of its own generation, named in the checkpoint, and
    # older generations are removed only once the new checkpoint is in place: a kill at any
    # point leaves a checkpoint whose replay file is the one saved with it.
    out_dir = folder.path
    replay_name = f"replay.{learner.updates}.npz" if config.save_replay else ""
    if replay_name:
        replay.save(out_dir / replay_name)
    state = {
        "learner": learner.state_dict(),
        "trajectory_states": torch.from_numpy(generator.states.copy()),
        "trajectory_modes": torch.from_numpy(generator.modes.copy()),
        "numpy_rng": rng.bit_generator.state,
        "torch_rng": torch.get_rng_state(),
        "wall_s": wall_s,
        "replay_saved": config.save_replay,
        "replay_file": replay_name,
        "config": config.to_dict(),
        "first_steps_sha256": first_steps_sha256,
    }
    folder.save_checkpoint(lambda tmp: torch.save(state, tmp))
    for old in out_dir.glob("replay*.npz"):
        if old.name != replay_name:
            old.unlink()


def train(config: TrainConfig, out_dir: Path, resume: bool = False, progress: bool = True,
          export: bool = True, first_steps_only: bool = False) -> Path | str:
    """Run (or resume) training; returns the path of the final weights file. first_steps_only:
    stop after FIRST_STEPS updates of the full run's schedule and return the online network's
    checksum (what the weights file of the full run records as training.first_steps)."""
    if first_steps_only and config.total_updates < FIRST_STEPS:
        raise ValueError(f"first_steps_only needs total_updates >= {FIRST_STEPS} (got {config.total_updates})")
    folder = RunFolder(out_dir, config)
    if config.torch_threads > 0:
        torch.set_num_threads(config.torch_threads)
    rng = seed_everything(config.seed)
    device = pick_device(config.device)
    model = EncounterModel(config.model)
    learner = QLearner(config, model, device)
    replay = ReplayMemory(config.replay_capacity, config.n_successors, model.input_dim)
    generator = SampleGenerator(model, config.samples_per_update, config.n_successors, rng,
                                coherent=config.policy_kind == "coherent")
    wall_before = 0.0
    first_steps_sha256 = None
    if resume:
        state = torch.load(folder.checkpoint_path, map_location=device, weights_only=True)
        learner.load_state_dict(state["learner"])
        generator.states = state["trajectory_states"].numpy().copy()
        if "trajectory_modes" in state:
            generator.modes = state["trajectory_modes"].numpy().copy()
        rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])
        wall_before = float(state["wall_s"])
        first_steps_sha256 = state.get("first_steps_sha256")
        replay_file = out_dir / state.get("replay_file", "replay.npz")
        if state["replay_saved"] and replay_file.is_file():
            replay.load(replay_file)
        print(f"resumed {out_dir} at update {learner.updates:,} ({learner.samples:,} samples, "
              f"replay {'restored' if len(replay) else 'to be refilled'})", file=sys.stderr)
    logger = RunLogger(folder, learner.updates if resume else None)

    start = time.monotonic()
    # Algorithm 2 draws random actions for the first replay_initial_samples; a resumed run
    # without a saved memory refills with random actions without advancing the counter.
    refill = resume and len(replay) == 0
    with tqdm(total=config.replay_initial_samples, desc="replay fill", unit="sample", disable=not progress,
              initial=min(len(replay), config.replay_initial_samples), leave=False) as bar:
        while len(replay) < config.replay_initial_samples:
            replay.store(*generator.generate(learner, rng, random_actions=refill))
            bar.update(config.samples_per_update)

    last_ckpt = time.monotonic()
    window_start, window_updates = time.monotonic(), 0
    acc = {"loss": 0.0, "q_mean": 0.0, "target_mean": 0.0}
    acc_n = 0
    bar = tqdm(total=config.total_updates, initial=learner.updates, desc="train", unit="upd",
               disable=not progress, dynamic_ncols=True)
    try:
        while learner.updates < config.total_updates:
            replay.store(*generator.generate(learner, rng))
            batch = replay.batch(replay.sample_indices(config.batch_size, rng))
            stats = learner.train_step(*batch)
            for key in acc:
                acc[key] += float(stats[key])
            acc_n += 1
            window_updates += 1
            bar.update(1)
            if learner.updates == FIRST_STEPS:
                first_steps_sha256 = network_sha256(learner.online)
                if first_steps_only:
                    return first_steps_sha256
            if learner.updates % config.log_every_updates == 0:
                now = time.monotonic()
                rate = window_updates / max(now - window_start, 1e-9)
                row = {"update": learner.updates, "samples": learner.samples,
                       "wall_s": round(wall_before + now - start, 2),
                       "train/loss": acc["loss"] / acc_n, "train/q_mean": acc["q_mean"] / acc_n,
                       "train/target_mean": acc["target_mean"] / acc_n,
                       "train/epsilon": float(epsilon_at(learner.samples, config)),
                       "perf/updates_per_s": rate, "replay/size": len(replay)}
                logger.log(row)
                bar.set_postfix(loss=f"{row['train/loss']:.2e}", eps=f"{row['train/epsilon']:.2f}")
                acc = dict.fromkeys(acc, 0.0)
                acc_n = 0
                window_start, window_updates = now, 0
            due_time = time.monotonic() - last_ckpt >= config.checkpoint_every_s
            due_count = config.checkpoint_every_updates and learner.updates % config.checkpoint_every_updates == 0
            if due_time or due_count:
                _save_checkpoint(folder, learner, generator, replay, rng,
                                 wall_before + time.monotonic() - start, config, first_steps_sha256)
                last_ckpt = time.monotonic()
    finally:
        bar.close()
        logger.close()
    wall_s = wall_before + time.monotonic() - start
    _save_checkpoint(folder, learner, generator, replay, rng, wall_s, config, first_steps_sha256)
    weights = save_weights(
        out_dir / "weights.pt", learner.online.cpu(), config.model, outputs=learner.space.metadata(),
        train_config=config.to_dict(), seed=config.seed, code_version=code_version(),
        training={"updates": learner.updates, "samples": learner.samples, "wall_s": round(wall_s, 1),
                  "target_updates": learner.updates // config.target_update_every,
                  "device": str(device), "torch": str(torch.__version__),
                  "torch_threads": torch.get_num_threads(),
                  "first_steps": {"steps": FIRST_STEPS, "sha256": first_steps_sha256}})
    if export:
        export_all(weights)
    (out_dir / "summary.json").write_text(json.dumps(
        {"updates": learner.updates, "samples": learner.samples, "train_wall_s": round(wall_s, 1),
         "parameters": learner.online.num_parameters(),
         "weights_bytes": weights.stat().st_size}, indent=2))
    return weights


def export_all(weights: Path) -> tuple[Path, list[Path]]:
    """Write the ONNX and NNet exports next to a weights file: one NNet for a memoryless
    network, one per mode (`NAME.mode_<MODE>.nnet`) for a coherent one. The ONNX's
    `advisory` output uses the advisory node's default online costs for the policy: its kind's
    COC margin and the reversal margin its weights file records."""
    from acas_dqn_ros.core.advisor import DEFAULT_COC_MARGIN, MODE_NAMES, policy_reversal_margin
    from acas_dqn_ros.core.export import export_nnet, export_onnx
    from acas_dqn_ros.core.policy import QNetworkPolicy

    policy = QNetworkPolicy.from_file(weights)
    network, meta, space = policy.network, policy.metadata, policy.output_space
    model = EncounterModel(policy.model_config)
    onnx_path = export_onnx(network, weights.with_suffix(".onnx"), {
        "dt_s": meta["dt_s"], "seed": meta.get("seed"), "code_version": meta.get("code_version", ""),
        "model_config": meta["model_config"]}, space=space, coc_margin=DEFAULT_COC_MARGIN[space.kind],
        reversal_margin=policy_reversal_margin(policy), range_max_m=model.config.range_max_m,
        vertical=(model.config.vertical_threshold_m, model.config.tau_max_s) if model.config.vertical else None)
    low = np.append(model.state_low, 0.0) if model.config.vertical else model.state_low
    high = np.append(model.state_high, model.config.tau_max_s) if model.config.vertical else model.state_high
    comment = f"dt_s={meta['dt_s']} seed={meta.get('seed')} {meta.get('code_version', '')}"
    if space.kind == "memoryless":
        return onnx_path, [export_nnet(network, weights.with_suffix(".nnet"), low, high, comment=comment)]
    paths = []
    for mode, name in enumerate(MODE_NAMES):
        safe = name.replace("/", "_")
        paths.append(export_nnet(network, weights.with_name(f"{weights.stem}.mode_{safe}.nnet"), low,
                                 high, comment=f"{comment}\nQ(s, mode {name}, a): coherence costs "
                                 "included", space=space, mode=mode))
    return onnx_path, paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="acas-train", description="Train the ACAS DQN (offline, ROS-free) and write its weights.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--config", type=Path, help="YAML preset, e.g. config/train/paper.yaml")
    parser.add_argument("--out", type=Path, help="run folder to create (runs/NAME)")
    parser.add_argument("--resume", type=Path, metavar="RUN",
                        help="continue the run in this folder from its last checkpoint")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-eval", action="store_true", help="skip the closed-loop evaluation at the end")
    add_config_arguments(parser)
    args = parser.parse_args(argv)
    try:
        out_dir, config = resolve_run(parser, args, TrainConfig)
    except (ValueError, FileNotFoundError) as exc:
        print(f"acas-train: error: {exc}", file=sys.stderr)
        return 2
    weights = train(config, out_dir, resume=bool(args.resume), progress=not args.no_progress)
    print(f"weights: {weights}")
    if config.eval_encounters > 0 and not args.no_eval:
        from .evaluate_cli import evaluate_run
        evaluate_run(weights, out_dir / "eval.json", config.eval_encounters)
    return 0


if __name__ == "__main__":
    sys.exit(main())
