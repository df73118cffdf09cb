"""acas-solve-table: the score-table baseline (Ong and Kochenderfer) by value iteration.

Same encounter model, reward and actions as the DQN (the core's EncounterModel). The
expectation over the pilot's bank and the two speed changes uses Gauss-Hermite sigma
points (or samples), and successors are read off the grid by multilinear interpolation.

Structure the solver exploits (all exact for the model):
- the speed changes are independent of the bank and of the position update, so their
  expectation is a small matrix on each speed axis, applied to the utility once a sweep;
- the position update and the turns depend on the banks only, so each (state, action) has
  one successor in (x, y, psi) per (ownship bank, intruder bank) point pair (bank_points for
  the paper's straight intruder), each spread over 8 grid nodes: one sparse matrix,
  built once, applied as a CSR mat-vec every sweep;
- the reward depends on the state and the action only (the separation of the straight
  5-second segment), so it is one precomputed array.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import resource
import shutil
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from acas_dqn_ros.core.actions import NUM_ACTIONS, RANGE
from acas_dqn_ros.core.advisor import MODE_ADVISORY, POLICY_KINDS, CoherenceCosts, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import SHIPPED_TABLES, default_table_path
from acas_dqn_ros.core.table import (TableGridConfig, UniformGrid, grid_points_to_states, load_table, save_table,
                                     states_to_grid_points)
from tqdm import tqdm

from .config import DictConfig, add_config_arguments, resolve_run
from .reproducible import numpy_dispatch_targets, pin_numpy_dispatch
from .run_folder import RunFolder
from .train import code_version


@dataclass
class SolveConfig(DictConfig):
    """Score-table solve by value iteration (the paper's baseline, Ong and Kochenderfer)."""

    config_kind = "solve config"

    seed: int = 0
    """Seed of the sampled noise quadrature (sigma points use none)."""
    gamma: float = 0.97
    """Discount factor; the DQN presets' value, so both solve the same MDP."""
    noise_quadrature: str = "sigma"
    """How bank and speed noise enter the expectation: sigma (Gauss-Hermite points) or sampled."""
    bank_points: int = 3
    """Points (sigma) or samples (sampled) of the pilot's true bank per state and action."""
    speed_points: int = 3
    """Points (sigma) or samples (sampled) of each aircraft's speed change."""
    intruder_bank_points: int = 3
    """Gauss-Hermite points of the intruder's bank per component of its mixture (a turning
    intruder's model only; the straight intruder has one point, at 0)."""
    tolerance: float = 1e-5
    """Stop when the largest Bellman residual max|Q_new - Q| of a sweep falls below this."""
    max_sweeps: int = 2000
    """Stop after this many sweeps even if not converged (the summary says so)."""
    quantize: bool = True
    """Store Q as uint16 codes on the table's range (about 2e-5 steps) instead of float32."""
    checkpoint_every_s: float = 60.0
    """Seconds between resumable checkpoints of Q."""
    threads: int = 0
    """torch CPU threads for the sweeps; 0 uses all cores."""
    build_chunk_states: int = 65_536
    """States per chunk while building the transition matrix (bounds the temporary memory)."""
    policy_kind: str = "coherent"
    """coherent (the advisory mode is part of the state, coherence costs apply) or memoryless (the paper's MDP)."""
    straight_intruder_share: float = 0.0
    """QMDP over the intruder's kind: the prior that it flies straight for the whole encounter
    (the rest: the model's turning intruder). > 0 solves both kinds' tables (run folders
    OUT/kind_straight and OUT/kind_turning) and stores share * Q_straight + (1 - share) *
    Q_turning: a policy that weighs the threat of an intruder holding its course against one
    that wanders, where the turning belief alone makes a slow threat from behind look likely
    to wander off (docs/results.md, "The overtaking hole"). 0: the model's belief alone; with
    a straight intruder in the model both kinds are one, and the solve is the one-kind solve."""
    grid: TableGridConfig = field(default_factory=TableGridConfig)
    """Table resolution"""
    model: EncounterModelConfig = field(default_factory=EncounterModelConfig)
    """Encounter model (reward and dynamics)"""
    costs: CoherenceCosts = field(default_factory=CoherenceCosts)
    """Coherence costs of the coherent model (reward units per advisory period)"""

    def __post_init__(self) -> None:
        if isinstance(self.grid, dict):
            self.grid = TableGridConfig(**self.grid)
        if isinstance(self.costs, dict):
            self.costs = CoherenceCosts.from_dict(self.costs)
        if isinstance(self.model, dict):
            self.model = EncounterModelConfig.from_dict(self.model)
        problems = []
        if not 0 < self.gamma < 1:
            problems.append("gamma must be in (0, 1) for value iteration to converge")
        if self.policy_kind not in POLICY_KINDS:
            problems.append(f"policy_kind must be one of {POLICY_KINDS} (got {self.policy_kind!r})")
        if self.noise_quadrature not in ("sigma", "sampled"):
            problems.append(f"noise_quadrature must be sigma or sampled (got {self.noise_quadrature!r})")
        for name in ("bank_points", "speed_points", "intruder_bank_points", "max_sweeps", "build_chunk_states"):
            if getattr(self, name) < 1:
                problems.append(f"{name} must be >= 1")
        if not self.tolerance > 0:
            problems.append("tolerance must be > 0")
        if not 0.0 <= self.straight_intruder_share < 1.0:
            problems.append(f"straight_intruder_share must be in [0, 1) (got {self.straight_intruder_share})")
        if self.model.vertical:
            ratio = self.grid.tau_step_s / self.model.dt_s
            if abs(ratio - round(ratio)) > 1e-9 or abs(self.model.tau_max_s / self.grid.tau_step_s
                                                      - round(self.model.tau_max_s / self.grid.tau_step_s)) > 1e-9:
                problems.append("grid.tau_step_s must be a whole number of periods and divide model.tau_max_s")
        if problems:
            raise ValueError("invalid solve config: " + "; ".join(problems))



def noise_quadrature(kind: str, n_points: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Standard-normal nodes and weights (sum 1): Gauss-Hermite or equal-weight samples."""
    if kind == "sigma":
        nodes, weights = np.polynomial.hermite_e.hermegauss(n_points)
        return nodes, weights / weights.sum()
    return rng.standard_normal(n_points), np.full(n_points, 1.0 / n_points)


def speed_transition(next_speed, axis: UniformGrid, nodes: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """T[i, j]: weight of grid speed j in the interpolated expectation from grid speed i of the
    1-D grid axis, the speed's walk next_speed(speed, z) (EncounterModel.next_speed, the
    ownship's or the intruder's)."""
    speeds_mps = axis.axes()[0]
    n, k = len(speeds_mps), len(nodes)
    nxt = next_speed(np.broadcast_to(speeds_mps[:, None], (n, k)), np.broadcast_to(nodes[None, :], (n, k)))
    index, w = axis.weights(nxt.reshape(-1, 1))  # (n * k, 2)
    w = w * np.tile(weights, n)[:, None]
    t = np.zeros((n, n))
    np.add.at(t, (np.repeat(np.arange(n), k * 2), index.ravel()), w.ravel())
    return t


class TableSolver:
    """Value iteration on the grid.

    Memoryless (the paper): Q(s, a) <- R(s, a) + gamma * E[max_a' Q(s', a')].
    Coherent: G(s, m) <- R(s, adv(m)) + gamma * E[max_a' (R_c[m, a'] + G(s', m(m, a')))], one
    value per state and mode (core.advisor); the kinematics, and so the transition matrices,
    are the memoryless ones.
    """

    def __init__(self, config: SolveConfig, progress: bool = True):
        self.config = config
        self.model = EncounterModel(config.model)
        self.space = output_space(config.policy_kind, config.costs)
        self.grid = config.grid.grid(config.model)
        self.grid_xy_psi = self.grid.sub_grid(3)
        self.n_speed_cells = int(self.grid.counts[3] * self.grid.counts[4])
        rng = np.random.default_rng(config.seed)
        own_nodes, own_weights = noise_quadrature(config.noise_quadrature, config.bank_points, rng)
        int_banks, int_weights = self.model.intruder_bank_quadrature(config.intruder_bank_points)
        # every (ownship bank, intruder bank) pair is one successor in (x, y, psi)
        self.bank_nodes = np.repeat(own_nodes, len(int_banks))
        self.intruder_banks_deg = np.tile(int_banks, len(own_nodes))
        self.bank_weights = np.outer(own_weights, int_weights).ravel()
        speed_nodes, speed_weights = noise_quadrature(config.noise_quadrature, config.speed_points, rng)
        self.t_own = speed_transition(lambda v, z: self.model.next_speed(v, z, "ownship"), self.grid.axis(3),
                                      speed_nodes, speed_weights)
        self.t_int = speed_transition(lambda v, z: self.model.next_speed(v, z, "intruder"), self.grid.axis(4),
                                      speed_nodes, speed_weights)
        states = grid_points_to_states(self.grid.points())
        # Grid nodes beyond range_max_m (the square's corners) are terminal: utility 0.
        self.active = states[:, RANGE] <= config.model.range_max_m
        self.active_index = np.flatnonzero(self.active)
        # output j of the table is backed up under advisory action_of_output[j]
        self.action_of_output = (MODE_ADVISORY if self.space.kind == "coherent" else np.arange(NUM_ACTIONS))
        self._build(states[self.active_index], progress)

    @property
    def n_outputs(self) -> int:
        return self.space.n_outputs

    def _build(self, states: np.ndarray, progress: bool) -> None:
        cfg = self.config
        n = len(states)
        k = len(self.bank_nodes)
        per_row = k * 8
        nnz = n * per_row  # per action
        index_dtype = np.int32 if nnz < 2 ** 31 - 1 and self.grid.size < 2 ** 31 - 1 else np.int64
        cols = np.empty((NUM_ACTIONS, nnz), dtype=index_dtype)
        vals = np.empty((NUM_ACTIONS, nnz), dtype=np.float32)
        rewards = np.empty((n, NUM_ACTIONS), dtype=np.float32)
        speed_cell = (self.active_index % self.n_speed_cells).astype(np.int64)
        actions = np.arange(NUM_ACTIONS)
        chunk = cfg.build_chunk_states
        bar = tqdm(total=n, desc="transitions", unit="state", unit_scale=True, disable=not progress,
                   dynamic_ncols=True)
        for start in range(0, n, chunk):
            s = states[start:start + chunk]
            m = len(s)
            # (m, 6, k) successors of every state under every action and bank point
            nxt, reward, _, terminal = self.model.transition(
                s[:, None, None, :], actions[None, :, None], self.bank_nodes[None, None, :], 0.0, 0.0,
                self.intruder_banks_deg[None, None, :])
            rewards[start:start + m] = reward[:, :, 0]
            xy_psi = states_to_grid_points(nxt)[:, :3]
            index3, w3 = self.grid_xy_psi.weights(xy_psi)
            index = index3.reshape(m, NUM_ACTIONS, k, 8) * self.n_speed_cells + speed_cell[start:start + m, None, None, None]
            w = (w3.reshape(m, NUM_ACTIONS, k, 8) * self.bank_weights[None, None, :, None]
                 * ~terminal[..., None])
            lo, hi = start * per_row, (start + m) * per_row
            cols[:, lo:hi] = index.transpose(1, 0, 2, 3).reshape(NUM_ACTIONS, -1)
            vals[:, lo:hi] = w.transpose(1, 0, 2, 3).reshape(NUM_ACTIONS, -1)
            bar.update(m)
        bar.close()
        crow = torch.from_numpy((np.arange(n + 1, dtype=np.int64) * per_row).astype(index_dtype))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # torch's "sparse CSR is beta" notice
            self.transitions = [torch.sparse_csr_tensor(crow, torch.from_numpy(cols[a]), torch.from_numpy(vals[a]),
                                                        size=(n, self.grid.size)) for a in range(NUM_ACTIONS)]
        self.rewards = torch.from_numpy(rewards[:, self.action_of_output])
        # the reward without the separation penalty: what a period costs while the aircraft are
        # not yet vertically close (the tau layers above 0)
        self.action_rewards = torch.from_numpy(np.broadcast_to(
            self.model.action_reward(self.action_of_output).astype(np.float32), (n, self.n_outputs)).copy())
        self._active_mask = torch.from_numpy(self.active.astype(np.float32))
        self._t_own = torch.from_numpy(self.t_own.astype(np.float32))
        self._t_int = torch.from_numpy(self.t_int.astype(np.float32))
        self._outputs_of_action = [torch.from_numpy(np.flatnonzero(self.action_of_output == a))
                                   for a in range(NUM_ACTIONS)]
        self._column = torch.from_numpy(self.space.column)  # (modes, 6)
        self._coherence = torch.from_numpy(self.space.rewards.astype(np.float32))
        self.nnz = nnz * NUM_ACTIONS
        self.matrix_bytes = cols.nbytes + vals.nbytes + crow.numpy().nbytes

    def initial_q(self) -> np.ndarray:
        return np.zeros((self.grid.size, self.n_outputs), dtype=np.float32)

    def utility(self, q: torch.Tensor) -> torch.Tensor:
        """U(s', j) = max_a' Q(s', j, a') for every grid node, (size, utilities): one column
        for the memoryless model, one per mode for the coherent one."""
        if self.space.kind == "memoryless":
            u = q.max(dim=1, keepdim=True).values
        else:
            # Q(s', m, a') = R_c[m, a'] + G(s', m(m, a')), for every mode m: (size, modes, 6)
            u = (q[:, self._column] + self._coherence).max(dim=2).values
        return u * self._active_mask[:, None]  # terminal corners count 0

    def expected_utility(self, q: torch.Tensor) -> torch.Tensor:
        """E[U(s', .)] after each output's advisory, for every active state, (n_active, n_outputs)."""
        return self.expected_of_utility(self.utility(q))

    def expected_of_utility(self, u: torch.Tensor) -> torch.Tensor:
        """E[u(s', .)] of given utilities of every grid node (size, utilities), as
        expected_utility takes them from Q."""
        n_xy_psi = self.grid.size // self.n_speed_cells
        c = u.shape[1]
        u = u.reshape(n_xy_psi, int(self.grid.counts[3]), int(self.grid.counts[4]), c)
        w = torch.einsum("ij,pjkc,lk->pilc", self._t_own, u, self._t_int).reshape(self.grid.size, c)
        out = torch.empty((len(self.active_index), self.n_outputs), dtype=u.dtype)
        for a, outputs in enumerate(self._outputs_of_action):
            if len(outputs) == 0:
                continue
            cols = w if c == 1 else w[:, outputs]
            out[:, outputs] = self.transitions[a] @ cols
        return out

    def backup(self, q: torch.Tensor) -> torch.Tensor:
        """One Bellman backup of the active states' values."""
        return self.rewards + self.config.gamma * self.expected_utility(q)

    def tau_layers(self, q0: torch.Tensor, progress: bool = True) -> torch.Tensor:
        """The altitude-aware table: layer 0 is the co-altitude solution q0; the layer at tau =
        k dt is one backup of layer k - 1 with the separation penalty off (the aircraft are not
        vertically close for this period, and tau falls by dt): ACAS Xu's tau-indexed logic.
        (n_tau, size, n_outputs)."""
        keep = set(round(t, 6) for t in self.config.grid.tau_layers_s(self.config.model))
        every = self.config.model.tau_layers_s
        layers, last = [q0], q0
        active = torch.from_numpy(self.active_index)
        for tau in tqdm(every[1:], desc="tau layers", unit="layer", disable=not progress, dynamic_ncols=True):
            nxt = torch.zeros_like(q0)
            nxt[active] = self.action_rewards + self.config.gamma * self.expected_utility(last)
            last = nxt
            if round(tau, 6) in keep:
                layers.append(nxt)
        return torch.stack(layers)


RUN_ONLY_FIELDS = ("max_sweeps", "tolerance", "checkpoint_every_s", "threads", "build_chunk_states", "quantize")
"""Solve-config fields that do not change the Q-values: a resumed run may change them."""


def _result_fields(config: dict) -> dict:
    return {k: v for k, v in config.items() if k not in RUN_ONLY_FIELDS}


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def intruder_kinds(config: SolveConfig) -> dict[str, SolveConfig]:
    """The two one-kind solves of a QMDP over the intruder's kind, by run-folder name."""
    one_kind = dataclasses.replace(config, straight_intruder_share=0.0)
    straight = dataclasses.replace(one_kind, model=dataclasses.replace(
        config.model, intruder_bank_noise_deg=0.0, intruder_turn_start_prob=0.0))
    return {"kind_straight": straight, "kind_turning": one_kind}


def solve(config: SolveConfig, out_dir: Path, resume: bool = False, progress: bool = True) -> dict:
    """Build, iterate to the tolerance (resume: from out_dir's checkpoint), write the table;
    with a straight_intruder_share, the two kinds' solves (each resumable in its own folder)
    and their mixture."""
    if config.straight_intruder_share > 0 and config.model.intruder_turns:
        return _solve_kinds(config, out_dir, resume, progress)  # (a straight model has one kind: one solve)
    return _solve_one(config, out_dir, resume, progress)


def _solve_kinds(config: SolveConfig, out_dir: Path, resume: bool, progress: bool) -> dict:
    folder = RunFolder(out_dir, config, "checkpoint.npz")
    # the run's own checkpoint holds only its config (each kind checkpoints in its folder):
    # what --resume and a refused second --out look for
    config_json = json.dumps(config.to_dict())
    if resume and folder.checkpoint_path.exists():
        with np.load(folder.checkpoint_path, allow_pickle=False) as ck:
            if _result_fields(json.loads(ck["config_json"].tobytes().decode())) != _result_fields(json.loads(config_json)):
                raise ValueError(f"{folder.checkpoint_path} was written by another config; use another --out")
    else:
        folder.save_checkpoint(lambda tmp: np.savez(tmp, config_json=np.frombuffer(config_json.encode(), dtype=np.uint8)))
    summaries = {}
    for name, kind_config in intruder_kinds(config).items():
        kind_dir = out_dir / name
        if resume and (kind_dir / "table.npz").is_file() and (kind_dir / "summary.json").is_file():
            summaries[name] = json.loads((kind_dir / "summary.json").read_text())
            continue
        if progress:
            print(f"solving the {name.split('_')[1]} intruder's table ({kind_dir})", flush=True)
        summaries[name] = _solve_one(kind_config, kind_dir, resume and (kind_dir / "checkpoint.npz").is_file(),
                                     progress)
    straight, turning = (load_table(out_dir / name / "table.npz") for name in ("kind_straight", "kind_turning"))
    q = kind_mixture(straight, turning, config.straight_intruder_share)
    del straight
    share = config.straight_intruder_share
    first, second = summaries["kind_straight"], summaries["kind_turning"]
    summary = dict(second)
    summary.update({
        "code_version": code_version(),
        "straight_intruder_share": share,
        "kinds": summaries,
        "build_s": round(first["build_s"] + second["build_s"], 2),
        "solve_s": round(first["solve_s"] + second["solve_s"], 2),
        "total_s": round(first["total_s"] + second["total_s"], 2),
        "sweeps": first["sweeps"] + second["sweeps"],
        "final_residual": max(first["final_residual"] or 0.0, second["final_residual"] or 0.0),
        "converged": bool(first["converged"] and second["converged"]),
        "peak_rss_mb": round(max(_peak_rss_mb(), first["peak_rss_mb"], second["peak_rss_mb"]), 1),
    })
    summary.pop("table_file_mb", None)
    table_path = save_table(out_dir / "table.npz", q, config.grid, config.model, quantize=config.quantize,
                            outputs=turning.metadata["outputs"], solve_config=config.to_dict(), solve_summary=summary,
                            residuals=turning.metadata.get("residuals", []))
    summary["table_file_mb"] = round(table_path.stat().st_size / 2 ** 20, 2)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def kind_mixture(straight, turning, share: float) -> np.ndarray:
    """The QMDP over the intruder's kind of two tables on one grid (float64):
    share * Q_straight + (1 - share) * Q_turning."""
    if straight.grid_config != turning.grid_config:
        raise ValueError("the two kinds' tables are on different grids")
    return share * straight.q_values.astype(np.float64) + (1.0 - share) * turning.q_values.astype(np.float64)


def _solve_one(config: SolveConfig, out_dir: Path, resume: bool, progress: bool) -> dict:
    folder = RunFolder(out_dir, config, "checkpoint.npz")
    if config.threads > 0:
        torch.set_num_threads(config.threads)
    ckpt_path = folder.checkpoint_path
    t0 = time.perf_counter()
    solver = TableSolver(config, progress)
    build_s = time.perf_counter() - t0
    q = solver.initial_q()
    sweep, solve_s_before, residuals = 0, 0.0, []
    if resume and ckpt_path.exists():
        with np.load(ckpt_path, allow_pickle=False) as ck:
            saved = json.loads(ck["config_json"].tobytes().decode())
            if _result_fields(saved) != _result_fields(json.loads(json.dumps(config.to_dict()))):
                raise ValueError(f"{ckpt_path} was written by another config; use another --out")
            q = ck["q"].copy()
            sweep = int(ck["sweep"])
            solve_s_before = float(ck["solve_s"])
            residuals = ck["residuals"].tolist()
        print(f"resuming from {ckpt_path} at sweep {sweep} (residual {residuals[-1] if residuals else float('nan'):.3g})")
    log = folder.log("solve_log.csv", ["sweep", "residual", "wall_s"], sweep if resume else None)
    qt = torch.from_numpy(q)
    active = torch.from_numpy(solver.active_index)
    bar = tqdm(total=config.max_sweeps, initial=sweep, desc="value iteration", unit="sweep",
               disable=not progress, dynamic_ncols=True)
    t_start = time.perf_counter()
    last_ckpt = t_start
    converged = bool(residuals) and residuals[-1] < config.tolerance

    def checkpoint() -> None:
        solve_s = np.float64(solve_s_before + time.perf_counter() - t_start)
        folder.save_checkpoint(lambda tmp: np.savez(
            tmp, q=qt.numpy(), sweep=np.int64(sweep), solve_s=solve_s, residuals=np.asarray(residuals, dtype=np.float64),
            config_json=np.frombuffer(json.dumps(config.to_dict()).encode(), dtype=np.uint8)))

    try:
        while not converged and sweep < config.max_sweeps:
            new_active = solver.backup(qt)
            residual = float((new_active - qt[active]).abs().max())
            qt[active] = new_active
            sweep += 1
            residuals.append(residual)
            converged = residual < config.tolerance
            log.write({"sweep": sweep, "residual": f"{residual:.6g}",
                       "wall_s": f"{solve_s_before + time.perf_counter() - t_start:.2f}"})
            if len(residuals) >= 3 and residuals[-2] > 0:
                rate = min(residuals[-1] / residuals[-2], 0.9999)
                if 0 < rate < 1 and residual > config.tolerance:
                    expected = sweep + math.ceil(math.log(config.tolerance / residual) / math.log(rate))
                    bar.total = min(config.max_sweeps, max(expected, sweep + 1))
            bar.set_postfix(residual=f"{residual:.2e}", refresh=False)
            bar.update(1)
            if time.perf_counter() - last_ckpt >= config.checkpoint_every_s:
                checkpoint()  # the log is flushed per row: on disk it covers every sweep the checkpoint holds
                last_ckpt = time.perf_counter()
    finally:
        bar.close()
        log.close()
    solve_s = solve_s_before + time.perf_counter() - t_start
    checkpoint()
    t_layers = time.perf_counter()
    q_out = qt.numpy().reshape(solver.grid.shape + (solver.n_outputs,))
    if config.model.vertical:
        q_out = solver.tau_layers(qt, progress).numpy().reshape(
            (len(config.grid.tau_layers_s(config.model)),) + solver.grid.shape + (solver.n_outputs,))
    layers_s = time.perf_counter() - t_layers
    solve_s += layers_s
    summary = {
        "code_version": code_version(),
        "grid_shape": list(solver.grid.shape),
        "n_states": solver.grid.size,
        "n_active_states": int(len(solver.active_index)),
        "policy_kind": solver.space.kind,
        "n_values": int(q_out.size),
        "transition_nonzeros": int(solver.nnz),
        "transition_matrix_mb": round(solver.matrix_bytes / 2 ** 20, 1),
        "build_s": round(build_s, 2),
        "solve_s": round(solve_s, 2),
        "total_s": round(build_s + solve_s, 2),
        "sweeps": sweep,
        "tau_layers_s": config.grid.tau_layers_s(config.model),
        "tau_layers_solve_s": round(layers_s, 2),
        "final_residual": residuals[-1] if residuals else None,
        "tolerance": config.tolerance,
        "converged": converged,
        "peak_rss_mb": round(_peak_rss_mb(), 1),
        "threads": torch.get_num_threads(),
        # numpy's kernels in force: the table's bits follow them (acas_trainer.reproducible)
        "numpy_dispatch": numpy_dispatch_targets(),
    }
    table_path = save_table(out_dir / "table.npz", q_out,
                            config.grid, config.model, quantize=config.quantize, outputs=solver.space.metadata(),
                            solve_config=config.to_dict(), solve_summary=summary,
                            residuals=[float(f"{r:.4g}") for r in residuals])
    summary["table_file_mb"] = round(table_path.stat().st_size / 2 ** 20, 2)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def build_config(argv: list[str] | None = None) -> tuple[SolveConfig, argparse.Namespace]:
    parser = argparse.ArgumentParser(
        prog="acas-solve-table",
        description="Solve the score-table baseline (QMDP, Ong and Kochenderfer) by value iteration on the "
                    "same encounter model, reward and actions as the DQN. Writes OUT/table.npz, a policy file "
                    "acas-eval, acas-compare and the advisory node (policy_type table) read.")
    parser.add_argument("--config", type=Path, default=None, help="YAML preset (config/table/*.yaml)")
    parser.add_argument("--out", type=Path, help="run folder to create")
    parser.add_argument("--resume", type=Path, metavar="RUN",
                        help="continue the solve in this folder from its last checkpoint")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--ship", choices=sorted(SHIPPED_TABLES), metavar="VARIANT",
                        help="also put the table where the node and the tools look for VARIANT's table "
                             "(policy_type table, no weights_path): the installed acas_dqn_ros package "
                             "and, run in the repository, its acas_dqn_ros/acas_dqn_ros/weights/ folder; "
                             f"one of {', '.join(sorted(SHIPPED_TABLES))} (the variants and their envelope bands)")
    add_config_arguments(parser, SolveConfig)
    args = parser.parse_args(argv)
    args.out, config = resolve_run(parser, args, SolveConfig, checkpoint="checkpoint.npz")
    return config, args


def table_matches_config(table_path: Path, config_path: Path) -> bool:
    """Whether a solved table file was made from this config (every field that changes the
    values; run-only fields aside), read from the table's own record: what ./setup.sh asks
    before it keeps a table made by an earlier config."""
    import yaml

    try:
        with np.load(table_path, allow_pickle=False) as data:
            meta = json.loads(data["metadata_json"].tobytes().decode("utf-8"))
        recorded = SolveConfig.from_dict(meta["solve_config"]).to_dict()
    except (OSError, KeyError, ValueError, TypeError):
        return False
    wanted = SolveConfig.from_dict(yaml.safe_load(Path(config_path).read_text()) or {}).to_dict()
    return _result_fields(json.loads(json.dumps(recorded))) == _result_fields(json.loads(json.dumps(wanted)))


REPOSITORY_WEIGHTS_DIR = Path("acas_dqn_ros/acas_dqn_ros/weights")
"""The source tree's weights folder (relative to the repository root): what a later
`pip install ./acas_dqn_ros` or colcon build installs."""


def ship_table(table: Path, variant: str) -> list[Path]:
    """Copy a solved table to where default_table_path(variant) looks, and into the
    repository's weights folder when run at the repository root; returns the paths written."""
    targets = [default_table_path(variant)]
    if REPOSITORY_WEIGHTS_DIR.is_dir():
        targets.append(REPOSITORY_WEIGHTS_DIR / SHIPPED_TABLES[variant])
    written = []
    for target in targets:
        if written and target.resolve() == written[0].resolve():
            continue  # an editable install: one folder
        tmp = target.with_name(target.name + ".tmp")
        shutil.copyfile(table, tmp)
        os.replace(tmp, target)
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> int:
    pin_numpy_dispatch(argv)  # the same table bits on every x86-64 CPU (acas_trainer.reproducible)
    try:
        config, args = build_config(argv)
        summary = solve(config, args.out, resume=bool(args.resume), progress=not args.no_progress)
        if args.ship and not summary["converged"]:
            raise ValueError(f"the solve did not converge ({summary['sweeps']} sweeps, residual "
                             f"{summary['final_residual']:.2e}): not shipped; resume with --resume {args.out}")
        shipped = ship_table(args.out / "table.npz", args.ship) if args.ship else []
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"acas-solve-table: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("acas-solve-table: interrupted; resume with --resume RUN_FOLDER",
              file=sys.stderr)
        return 130
    print(json.dumps(summary, indent=2))
    status = "converged" if summary["converged"] else "NOT converged"
    print(f"{status}: {summary['sweeps']} sweeps, residual {summary['final_residual']:.2e}; "
          f"{summary['n_values']:,} Q-values; build {summary['build_s']} s + solve {summary['solve_s']} s; "
          f"peak RSS {summary['peak_rss_mb']} MB; table {args.out / 'table.npz'} ({summary['table_file_mb']} MB)")
    for path in shipped:
        print(f"shipped as the {args.ship} table: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
