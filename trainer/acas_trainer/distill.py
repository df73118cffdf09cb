"""acas-distill: compress a solved score table into a network, as the ACAS Xu networks were made.

The table's values (one per state and output: per next mode for a coherent table, per
advisory for a memoryless one) are regressed by a small ReLU network on states drawn afresh
every step, uniformly over the model's state box (the paper's G.randomState), so there is
no fixed data set to overfit. The network then is a policy with the table's output space:
the advisor adds the same coherence rewards to it. Resumable from its checkpoint like
acas-train.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from acas_dqn_ros.core.weights_file import save_weights
from acas_dqn_ros.core.actions import PSI, STATE_NAMES, THETA, V_INT, V_OWN
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import MIRROR_FOLDS, PERIODIC_INPUT_NAMES, QNetwork, fold_states
from acas_dqn_ros.core.table import load_table
from tqdm import tqdm

from .config import DictConfig, add_config_arguments, resolve_run
from .run_folder import RunFolder
from .train import FIRST_STEPS, code_version, export_all, network_sha256, seed_everything  # noqa: F401


@dataclass
class DistillConfig(DictConfig):
    """Distillation of a score table into a network (supervised regression of its values)."""

    config_kind = "distillation config"

    table: str = "acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent.npz"
    """Score table to distill (.npz from acas-solve-table), or the run folder of a solve over the
    intruder's kind (straight_intruder_share: kind_straight/ and kind_turning/ beside its
    table.npz), whose two tables become one network of two kinds mixed online by the belief
    (core.kind_belief); relative paths from the working directory."""
    periodic_angles: bool = False
    """Feed the bearing and the relative heading to the network as periodic pairs
    (core.network): no seam at +-180 deg, where a raw angle's input box ends (from behind,
    head-on). False: raw angles, the networks of before."""
    closest_approach_inputs: bool = False
    """Feed the network the straight-line time to the closest approach, the miss of the
    relative track and the closing speed beside its inputs (core.network): a slow overtake's
    pit is a plain region in them. Its ONNX graph computes them, its NNet files take them as
    inputs after the states, and the verifier bounds them over each box. False: the inputs
    alone."""
    mirror_fold: str = ""
    """Fold the network by the left/right mirror (core.network): "miss" fits it only on states
    whose straight-line miss is >= 0 (every drawn state with a negative miss is mirrored before
    the table is looked up) and answers a state with a negative miss as the mirror of its
    mirror image, so the step of each turn's value exactly behind (the mirror's fixed point) is
    the fold, not a rounded-off ridge. Its weights file records the fold; the core policy, the
    ONNX export and the verifier answer through it, its NNet files hold the side it fits. "":
    no fold, the networks of before."""
    seed: int = 0
    """Seed of the network initialization and the sampled states."""
    hidden_sizes: list = field(default_factory=lambda: [128, 128, 128, 128])
    """Widths of the hidden ReLU layers, input to output."""
    total_steps: int = 30_000
    """Gradient steps."""
    batch_size: int = 2048
    """States per step, drawn afresh uniformly over the state box."""
    near_fraction: float = 0.5
    """Share of each batch drawn with range under near_range_m (where the advisories are decided)."""
    near_range_m: float = 1500.0
    """Range bound of the near share of each batch (m)."""
    learning_rate: float = 0.002
    """Adam learning rate at the start; cosine-annealed to lr_final."""
    lr_final: float = 1.0e-5
    """Learning rate at the last step."""
    torch_threads: int = 0
    """CPU threads for torch; 0 uses all cores. The network's bits depend on it (torch splits
    its sums by thread): a re-make that must match a policy bit for bit sets the count its
    weights file records (training.torch_threads)."""
    checkpoint_every_s: float = 60.0
    """Seconds between resumable checkpoints."""
    log_every_steps: int = 500
    """Steps between logged scalars."""
    eval_encounters: int = 20_000
    """Encounters per set of the closed-loop evaluation at the end (0: skip)."""
    tau_zero_fraction: float = 0.3
    """Altitude-aware tables: share of each batch at tau 0 (co-altitude, where the separation is
    decided); the rest draws tau uniformly over [0, tau_max_s]."""
    seam_fraction: float = 0.0
    """Share of each batch (taken from its near share) whose relative heading is drawn within
    seam_width_rad of +-180 deg, half on each side: head-on, where the network's psi input
    wraps from +pi to -pi and each side is an edge of the input box (0: none, the draws of before)."""
    seam_width_rad: float = 0.3
    """Width of the seam band on each side of +-180 deg (rad)."""
    behind_fraction: float = 0.0
    """Share of each batch (taken from its near share, after the seam rows) whose bearing is
    drawn within behind_width_rad of +-180 deg, half on each side: an intruder behind, where the
    values of turning either way meet in a kink that a network fitted on uniform draws rounds
    off (0: none, the draws of before)."""
    behind_width_rad: float = 0.3
    """Width of the behind band on each side of +-180 deg (rad)."""
    behind_psi_width_rad: float = float(np.pi)
    """Relative heading of the behind rows, drawn within this of 0 (rad): below pi, an aircraft
    behind on nearly the ownship's heading, the overtaking geometry (pi: any heading, the draws
    of before)."""
    speed_margin_mps: float = 0.0
    """Both aircraft's speeds drawn this far beyond the envelope on each side (not below 0), where
    the table answers as at its edge, as the advisor clamps a speed there: the envelope's edges
    (own 10 / intruder 20 m/s is the fastest overtake of the drone band) are then inside the
    fit's domain, not at its boundary. On the default's table it did not lower the fit's error
    there (docs/results.md, "Where the network's fit errs behind"). 0: the draws of before."""
    value_depth_weight: float = 0.0
    """Weighted value regression: each state's squared errors weighted by 1 + value_depth_weight
    x |the mean of its table values| (Q units), so the deep values close to a slow threat (a
    slow overtake's, -20 to -26) weigh more than the shallow ones far away. On the default's
    table 0.1 did not lower the fit's error behind (docs/results.md, "Where the network's fit
    errs behind"). 0: every state alike, the plain regression of before."""
    decision_loss_weight: float = 0.0
    """Weight of the decision term added to the value regression: in every mode, the KL
    divergence of the network's advisory distribution softmax(Q / decision_temperature_q) from
    the table's (policy distillation). The advisory depends only on the differences of Q
    between advisories, which are mostly far smaller than the values' spread, so a plain value
    fit errs most where the choice is close. 0: the value regression alone."""
    decision_temperature_q: float = 0.1
    """Temperature of the decision term (Q units): differences of Q well under it count as ties."""
    difference_loss_weight: float = 0.0
    """Weight of the differences term added to the value regression: each kind's outputs
    centred on their mean over the outputs, fitted to the table's centred values (mean squared
    error). The decision rule reads only the differences between the values of the next
    modes, never their common level; the plain regression weighs both alike, so where the
    values are deep (a slow overtake's, -20 to -26) it spends the fit on the level. 0: the sums
    of before."""
    reversal_margin: float = 0.0
    """The decision rule's online cost against a reversal (Q units) chosen with this network on
    the tuning sets: recorded in its weights file (decision_rule), it is the margin the advisory
    node, acas-eval, acas-verify and the ONNX export fly the network with unless told otherwise.
    Not part of the fit: the network's tensors are the same for any value. 0: the policy's own
    costs alone."""

    def __post_init__(self) -> None:
        self.hidden_sizes = [int(h) for h in self.hidden_sizes]
        problems = [f"{n} must be >= 1" for n in ("total_steps", "batch_size", "log_every_steps")
                    if getattr(self, n) < 1]
        if not 0.0 <= self.near_fraction <= 1.0 or not 0.0 <= self.tau_zero_fraction <= 1.0:
            problems.append("near_fraction and tau_zero_fraction must be in [0, 1]")
        if not 0.0 <= self.seam_fraction <= self.near_fraction:
            problems.append("seam_fraction must be in [0, near_fraction] (the seam rows are near ones)")
        if not 0.0 <= self.behind_fraction <= self.near_fraction - self.seam_fraction:
            problems.append("behind_fraction must be in [0, near_fraction - seam_fraction] (its rows are near "
                            "ones after the seam rows)")
        if not all(0.0 < w <= np.pi for w in (self.seam_width_rad, self.behind_width_rad, self.behind_psi_width_rad)):
            problems.append("seam_width_rad, behind_width_rad and behind_psi_width_rad must be in (0, pi]")
        if not self.speed_margin_mps >= 0:
            problems.append(f"speed_margin_mps must be >= 0 (got {self.speed_margin_mps})")
        if not self.value_depth_weight >= 0:
            problems.append(f"value_depth_weight must be >= 0 (got {self.value_depth_weight})")
        if not self.decision_loss_weight >= 0 or not self.decision_temperature_q > 0:
            problems.append("decision_loss_weight must be >= 0 and decision_temperature_q > 0")
        if not self.difference_loss_weight >= 0:
            problems.append(f"difference_loss_weight must be >= 0 (got {self.difference_loss_weight})")
        if not 0.0 <= self.reversal_margin <= 10.0:
            problems.append(f"reversal_margin must be in [0, 10] (got {self.reversal_margin})")
        if not self.learning_rate > 0 or not self.lr_final >= 0:
            problems.append("learning rates must be positive")
        if not self.hidden_sizes or min(self.hidden_sizes) < 1:
            problems.append("hidden_sizes must be positive widths")
        if self.mirror_fold not in ("",) + MIRROR_FOLDS:
            problems.append(f"mirror_fold must be one of {[''] + list(MIRROR_FOLDS)} (got {self.mirror_fold!r})")
        if problems:
            raise ValueError("invalid distillation config: " + "; ".join(problems))


def sample_states(model: EncounterModel, n: int, near_fraction: float, near_range_m: float,
                  rng: np.random.Generator, seam_fraction: float = 0.0, seam_width_rad: float = 0.3,
                  behind_fraction: float = 0.0, behind_width_rad: float = 0.3,
                  behind_psi_width_rad: float = float(np.pi), speed_margin_mps: float = 0.0) -> np.ndarray:
    states = model.random_states(n, rng)
    if speed_margin_mps > 0:  # drawn only when asked: a config without it keeps its random stream
        lo = np.maximum(model.state_low[[V_OWN, V_INT]] - speed_margin_mps, 0.0)
        hi = model.state_high[[V_OWN, V_INT]] + speed_margin_mps
        states[:, [V_OWN, V_INT]] = rng.uniform(lo, hi, size=(n, 2))
    n_near = int(round(n * near_fraction))
    states[:n_near, 0] = rng.uniform(0.0, min(near_range_m, model.config.range_max_m), n_near)
    n_seam = min(int(round(n * seam_fraction)), n_near)
    if n_seam:  # drawn only when asked: a config without it keeps its random stream
        inside = rng.uniform(0.0, seam_width_rad, n_seam)
        states[:n_seam, PSI] = np.where(rng.random(n_seam) < 0.5, -np.pi + inside, np.pi - inside)
    n_behind = min(int(round(n * behind_fraction)), n_near - n_seam)
    if n_behind:  # likewise
        inside = rng.uniform(0.0, behind_width_rad, n_behind)
        rows = slice(n_seam, n_seam + n_behind)
        states[rows, THETA] = np.where(rng.random(n_behind) < 0.5, -np.pi + inside, np.pi - inside)
        if behind_psi_width_rad < np.pi:  # likewise
            states[rows, PSI] = rng.uniform(-behind_psi_width_rad, behind_psi_width_rad, n_behind)
    return states


def sample_tau(model: EncounterModel, n: int, zero_fraction: float, rng: np.random.Generator) -> np.ndarray:
    """tau (s) of a batch for an altitude-aware table: zero_fraction at 0, the rest uniform."""
    tau = rng.uniform(0.0, model.config.tau_max_s, n)
    tau[rng.random(n) < zero_fraction] = 0.0
    return tau


def table_codes_sha256(table) -> str:
    """SHA-256 of a score table's stored values (uint16 codes or float32), bit for bit."""
    stored = getattr(table.stored, "codes", table.stored)
    return hashlib.sha256(np.ascontiguousarray(stored).tobytes()).hexdigest()


class DecisionTerm:
    """Q(s, p, .) of every mode p from a policy's outputs G(s, .) (the advisor's rule,
    Q = rewards[p, a] + G(s, column[p, a])), and the decision term and agreement on them."""

    def __init__(self, space, temperature_q: float):
        self.column = torch.from_numpy(np.asarray(space.column, dtype=np.int64))
        self.rewards = torch.from_numpy(np.asarray(space.rewards, dtype=np.float32))
        self.temperature_q = float(temperature_q)

    def q(self, outputs: torch.Tensor) -> torch.Tensor:
        """(N, NUM_MODES, 6) from (N, n_outputs)."""
        return self.rewards + outputs[:, self.column]

    def loss(self, q_network: torch.Tensor, q_table: torch.Tensor) -> torch.Tensor:
        """Mean over states and modes of KL(softmax(q_table / T) || softmax(q_network / T))."""
        target = F.log_softmax(q_table / self.temperature_q, dim=-1)
        own = F.log_softmax(q_network / self.temperature_q, dim=-1)
        return (target.exp() * (target - own)).sum(dim=-1).mean()

    @staticmethod
    def agreement(q_network: torch.Tensor, q_table: torch.Tensor) -> float:
        """Share of (state, mode) pairs whose best advisory is the table's."""
        return float((q_network.argmax(dim=-1) == q_table.argmax(dim=-1)).float().mean())


def centred_mse(outputs: torch.Tensor, target: torch.Tensor, n_kinds: int) -> torch.Tensor:
    """Mean squared error of each kind's outputs centred on their own mean over the outputs
    against the table's values centred alike: the error of the differences between values, which
    is what decides, apart from the common level."""
    n = outputs.shape[0]
    out = outputs.reshape(n, n_kinds, -1)
    tgt = target.reshape(n, n_kinds, -1)
    return F.mse_loss(out - out.mean(dim=2, keepdim=True), tgt - tgt.mean(dim=2, keepdim=True))


def load_tables(path: str | Path) -> tuple[list, float | None]:
    """The tables a distillation regresses, and the prior share of the first kind: one table
    (prior None), or a kind solve's folder's straight and turning tables (its share)."""
    from acas_dqn_ros.core.policy import KIND_FOLDERS
    from acas_dqn_ros.core.table import table_file_metadata

    path = Path(path)
    if not path.is_dir():
        return [load_table(path)], None
    missing = [k for k in KIND_FOLDERS if not (path / k / "table.npz").is_file()]
    if missing or not (path / "table.npz").is_file():
        raise ValueError(f"{path}: a folder to distill must be a solve over the intruder's kind, with table.npz, "
                         f"{'/table.npz, '.join(KIND_FOLDERS)}/table.npz (missing: {missing or ['table.npz']})")
    share = table_file_metadata(path / "table.npz").get("solve_config", {}).get("straight_intruder_share")
    if not share or not 0.0 < float(share) < 1.0:
        raise ValueError(f"{path}/table.npz records no straight_intruder_share in (0, 1) (got {share})")
    tables = [load_table(path / k / "table.npz") for k in KIND_FOLDERS]
    if tables[0].output_space.metadata() != tables[1].output_space.metadata():
        raise ValueError(f"{path}: the two kinds' tables have different outputs")
    if tables[0].model_config.vertical != tables[1].model_config.vertical:
        raise ValueError(f"{path}: one kind's table is altitude-aware, the other's is not")
    return tables, float(share)


def _lr_at(step: int, config: DistillConfig) -> float:
    frac = min(step / max(config.total_steps, 1), 1.0)
    return float(config.lr_final + 0.5 * (config.learning_rate - config.lr_final) * (1.0 + np.cos(np.pi * frac)))


def distill(config: DistillConfig, out_dir: Path, resume: bool = False, progress: bool = True,
            first_steps_only: bool = False) -> Path | str:
    """Run a distillation into out_dir and return its weights file. first_steps_only: stop
    after FIRST_STEPS steps of the full run's schedule and return the network's checksum
    (what the weights file of the full run records as training.first_steps)."""
    folder = RunFolder(out_dir, config)
    if config.torch_threads > 0:
        torch.set_num_threads(config.torch_threads)
    tables, kind_prior = load_tables(config.table)
    table = tables[-1]  # a kind solve's model is the turning kind's (its straight kind's intruder never banks)
    space = table.output_space
    if config.reversal_margin and space.kind != "coherent":
        raise ValueError(f"reversal_margin {config.reversal_margin:g}: a {space.kind} table's network has no "
                         "advisory mode to reverse against; only 0")
    model = EncounterModel(table.model_config)
    rng = seed_everything(config.seed)
    periodic = [STATE_NAMES.index(n) for n in PERIODIC_INPUT_NAMES] if config.periodic_angles else []
    n_kinds = len(tables)
    fold = config.mirror_fold or None
    network = QNetwork(config.hidden_sizes, model.input_mean, model.input_range, space.n_outputs * n_kinds,
                       model.input_dim, periodic, n_kinds, kind_prior, config.closest_approach_inputs,
                       mirror_fold=fold, output_mirror=space.mirror if fold else None)
    k_out = space.n_outputs
    optimizer = torch.optim.Adam(network.parameters(), lr=config.learning_rate)
    step, wall_before = 0, 0.0
    first_steps_sha256 = None
    if resume:
        state = torch.load(folder.checkpoint_path, map_location="cpu", weights_only=True)
        network.load_state_dict(state["network"])
        optimizer.load_state_dict(state["optimizer"])
        rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])
        step, wall_before = int(state["step"]), float(state["wall_s"])
        first_steps_sha256 = state.get("first_steps_sha256")
        print(f"resumed {out_dir} at step {step:,}", file=sys.stderr)
    log = folder.log("distill_log.csv", ["step", "wall_s", "loss", "rmse", "decision_kl", "agreement", "lr"],
                     step if resume else None)
    decision = DecisionTerm(space, config.decision_temperature_q)
    start = time.monotonic()

    def save_checkpoint() -> None:
        state = {"network": network.state_dict(), "optimizer": optimizer.state_dict(),
                 "numpy_rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(), "step": step,
                 "wall_s": wall_before + time.monotonic() - start, "config": config.to_dict(),
                 "first_steps_sha256": first_steps_sha256}
        folder.save_checkpoint(lambda tmp: torch.save(state, tmp))

    last_ckpt = time.monotonic()
    acc, acc_mse, acc_n = 0.0, 0.0, 0
    bar = tqdm(total=config.total_steps, initial=step, desc="distill", unit="step", disable=not progress,
               dynamic_ncols=True)
    try:
        while step < config.total_steps:
            states = sample_states(model, config.batch_size, config.near_fraction, config.near_range_m, rng,
                                   config.seam_fraction, config.seam_width_rad, config.behind_fraction,
                                   config.behind_width_rad, config.behind_psi_width_rad, config.speed_margin_mps)
            if fold:  # the side the network fits (its forward folds the rest onto it)
                states = fold_states(states)
            if model.config.vertical:
                tau = sample_tau(model, config.batch_size, config.tau_zero_fraction, rng)
                looked_up = [t.lookup(states, tau) for t in tables]
                states = np.concatenate([states, tau[:, None]], axis=1)
            else:
                looked_up = [t.lookup(states) for t in tables]
            target = torch.from_numpy((looked_up[0] if n_kinds == 1 else np.concatenate(looked_up, axis=1))
                                      .astype(np.float32))
            lr = _lr_at(step, config)
            for group in optimizer.param_groups:
                group["lr"] = lr
            outputs = network.side_forward(torch.from_numpy(states.astype(np.float32)))
            if config.value_depth_weight > 0:
                depth = 1.0 + config.value_depth_weight * target.mean(dim=1, keepdim=True).abs()
                mse = (depth * (outputs - target) ** 2).sum() / (depth.sum() * target.shape[1])
            else:  # the plain regression, its sums exactly those of before
                mse = F.mse_loss(outputs, target)
            if config.decision_loss_weight > 0:  # each kind's decisions (one kind: the sums of before)
                kl = sum(decision.loss(decision.q(outputs[:, k * k_out:(k + 1) * k_out]),
                                       decision.q(target[:, k * k_out:(k + 1) * k_out])) for k in range(n_kinds))
                loss = mse + config.decision_loss_weight * (kl / n_kinds)
            else:  # the value regression alone, its sums exactly those of before
                loss = mse
            if config.difference_loss_weight > 0:
                loss = loss + config.difference_loss_weight * centred_mse(outputs, target, n_kinds)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            step += 1
            if step == FIRST_STEPS:
                first_steps_sha256 = network_sha256(network)
                if first_steps_only:
                    return first_steps_sha256
            acc += float(loss.detach())
            acc_mse += float(mse.detach())
            acc_n += 1
            bar.update(1)
            if step % config.log_every_steps == 0:
                # the decision figures of this step's batch (2,048 states x 10 modes), for every
                # run alike; the loss and RMSE are the means since the last row
                with torch.no_grad():  # the last kind's (the turning one's for two kinds)
                    q_network = decision.q(outputs.detach()[:, -k_out:])
                    q_table = decision.q(target[:, -k_out:])
                    kl, agreement = float(decision.loss(q_network, q_table)), decision.agreement(q_network, q_table)
                rmse = (acc_mse / acc_n) ** 0.5
                log.write({"step": step, "wall_s": f"{wall_before + time.monotonic() - start:.2f}",
                           "loss": f"{acc / acc_n:.6g}", "rmse": f"{rmse:.6g}", "decision_kl": f"{kl:.6g}",
                           "agreement": f"{agreement:.4f}", "lr": f"{lr:.3g}"})
                bar.set_postfix(rmse=f"{rmse:.2e}", agree=f"{agreement:.3f}")
                acc, acc_mse, acc_n = 0.0, 0.0, 0
            if time.monotonic() - last_ckpt >= config.checkpoint_every_s:
                save_checkpoint()
                last_ckpt = time.monotonic()
    finally:
        bar.close()
        log.close()
    wall_s = wall_before + time.monotonic() - start
    save_checkpoint()
    kinds = {} if n_kinds == 1 else {"kinds": {
        "names": ["straight", "turning"], "tables_codes_sha256": [table_codes_sha256(t) for t in tables]}}
    weights = save_weights(
        out_dir / "weights.pt", network, table.model_config, outputs=space.metadata(), **kinds,
        decision_rule={"reversal_margin": float(config.reversal_margin)},
        train_config={"distill": config.to_dict()}, seed=config.seed, code_version=code_version(),
        training={"method": "distillation", "table": str(config.table),
                  "table_solve_config": table.metadata.get("solve_config"), "steps": step,
                  "table_codes_sha256": table_codes_sha256(table),
                  "first_steps": {"steps": FIRST_STEPS, "sha256": first_steps_sha256},
                  "wall_s": round(wall_s, 1), "torch": str(torch.__version__),
                  "torch_threads": torch.get_num_threads()})
    export_all(weights)
    (out_dir / "summary.json").write_text(json.dumps(
        {"method": "distillation", "steps": step, "train_wall_s": round(wall_s, 1),
         "parameters": network.num_parameters(), "weights_bytes": weights.stat().st_size}, indent=2))
    return weights


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="acas-distill", description="Distill a solved score table (acas-solve-table) into a small network "
        "policy with the same outputs (coherent or memoryless). Writes OUT/weights.pt, .onnx and .nnet.")
    parser.add_argument("--config", type=Path, help="YAML preset, e.g. config/distill/coherent.yaml")
    parser.add_argument("--out", type=Path, help="run folder to create")
    parser.add_argument("--resume", type=Path, metavar="RUN", help="continue the run in this folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-eval", action="store_true", help="skip the closed-loop evaluation at the end")
    add_config_arguments(parser, DistillConfig)
    args = parser.parse_args(argv)
    try:
        out_dir, config = resolve_run(parser, args, DistillConfig)
        weights = distill(config, out_dir, resume=bool(args.resume), progress=not args.no_progress)
    except (ValueError, FileNotFoundError) as exc:
        print(f"acas-distill: error: {exc}", file=sys.stderr)
        return 2
    print(f"weights: {weights}")
    if config.eval_encounters > 0 and not args.no_eval:
        from .evaluate_cli import evaluate_run
        evaluate_run(weights, out_dir / "eval.json", config.eval_encounters)
    return 0


if __name__ == "__main__":
    sys.exit(main())
