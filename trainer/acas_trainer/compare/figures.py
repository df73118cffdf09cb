"""The figures of a comparison: agreement of two policies by region, memory, making time,
lookup speed."""
from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
from acas_dqn_ros.core.actions import (
    IS_ALERT,
    PSI,
    RANGE,
    THETA,
    TURN_SENSE,
    V_INT,
    V_OWN,
)
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_dqn_ros.core.table import ScoreTablePolicy

CONFLICT_RANGE_M = 1500.0


def range_rate_mps(states: np.ndarray) -> np.ndarray:
    """d(range)/dt of straight flight: negative when the aircraft close."""
    states = np.asarray(states, dtype=np.float64)
    theta, psi = states[:, THETA], states[:, PSI]
    vx = states[:, V_INT] * np.cos(psi) - states[:, V_OWN]
    vy = states[:, V_INT] * np.sin(psi)
    return np.cos(theta) * vx + np.sin(theta) * vy


def conflict_region_states(model: EncounterModel, n: int, rng: np.random.Generator,
                           max_range_m: float = CONFLICT_RANGE_M) -> np.ndarray:
    """States drawn uniformly over the conflict region: range under max_range_m, closing."""
    chunks, have = [], 0
    while have < n:
        s = model.random_states(4 * n, rng)
        s[:, RANGE] = s[:, RANGE] * (max_range_m / model.config.range_max_m)
        s = s[range_rate_mps(s) < 0.0]
        chunks.append(s)
        have += len(s)
    return np.concatenate(chunks)[:n]


def agreement(codes_a: np.ndarray, codes_b: np.ndarray) -> dict[str, float]:
    """How two policies' advisories agree on the same states.

    advisory: same advisory; alert: both alert or both COC; sense: among states where both
    alert, the same turn direction (straight counts as its own sense).
    """
    codes_a, codes_b = np.asarray(codes_a), np.asarray(codes_b)
    if codes_a.shape != codes_b.shape or codes_a.size == 0:
        raise ValueError("agreement needs two non-empty advisory arrays of one shape")
    alert_a, alert_b = IS_ALERT[codes_a], IS_ALERT[codes_b]
    both = alert_a & alert_b
    return {
        "advisory": float(np.mean(codes_a == codes_b)),
        "alert": float(np.mean(alert_a == alert_b)),
        "sense": float(np.mean(TURN_SENSE[codes_a[both]] == TURN_SENSE[codes_b[both]])) if both.any() else float("nan"),
        "alert_rate_a": float(alert_a.mean()),
        "alert_rate_b": float(alert_b.mean()),
        "n_states": int(codes_a.size),
    }


def policy_codes(policy, states: np.ndarray, coc_margin: float, mode: int = INITIAL_MODE) -> np.ndarray:
    """The advisories of a policy with this COC margin, in one mode (the encounter's first)."""
    return Advisor(policy, coc_margin).decide(states, mode)[0]


def display_path(path: Path) -> str:
    """A path as a reader can find it: relative to here, or the shipped file's package path."""
    path = Path(path).resolve()
    if path.parent.name == "weights" and path.parent.parent.name == "acas_dqn_ros":
        return f"acas_dqn_ros/acas_dqn_ros/weights/{path.name} (shipped)"
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _mb(n_bytes: float) -> float:
    return round(n_bytes / 2 ** 20, 3)


def memory_figures(dqn: QNetworkPolicy, table: ScoreTablePolicy, weights_path: Path, table_path: Path) -> dict:
    n_params = sum(p.numel() for p in dqn.network.parameters())
    return {
        "table_values": table.table.n_values,
        "table_float32_mb": _mb(table.table.nbytes),
        "table_file_mb": _mb(table_path.stat().st_size),
        "network_parameters": int(n_params),
        "network_float32_mb": _mb(4 * n_params),
        "network_file_mb": _mb(weights_path.stat().st_size),
        "ratio_float32": round(table.table.nbytes / (4 * n_params), 1),
    }


def time_figures(dqn: QNetworkPolicy, table: ScoreTablePolicy) -> dict:
    solve = table.metadata.get("solve_summary", {})
    training = dqn.metadata.get("training", {})
    return {
        "table_solve_s": solve.get("total_s"),
        "table_build_s": solve.get("build_s"),
        "table_sweeps": solve.get("sweeps"),
        "table_threads": solve.get("threads"),
        "table_peak_rss_mb": solve.get("peak_rss_mb"),
        "table_converged": solve.get("converged"),
        "dqn_training_s": training.get("wall_s"),
        "dqn_updates": training.get("updates", training.get("steps")),
        "dqn_method": training.get("method", "DQN (Q-learning)"),
    }


def lookup_speed(policy, states: np.ndarray, repeats: int = 3) -> float:
    """States per second through the policy's values, best of a few runs."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        policy.values(states)
        best = min(best, time.perf_counter() - t)
    return len(states) / best
