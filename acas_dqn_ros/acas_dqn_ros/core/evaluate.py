"""Closed-loop Monte Carlo evaluation in the core encounter model, vectorized.

Encounter sets are drawn from a seed: straight-line geometry with a chosen time and
distance of closest approach, and the standard-normal noise of every step. Each policy
compared flies the very same encounters with the very same noise.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .actions import IS_ALERT, NUM_ACTIONS, RANGE, STATE_DIM, TURN_SENSE
from .advisor import INITIAL_MODE, Advisor
from .model import EncounterModel


@dataclass(frozen=True)
class EncounterSetConfig:
    """A seeded set of encounters, straight-line closest approach as given."""

    name: str = "conflict"
    n_encounters: int = 100_000
    seed: int = 12345
    t_cpa_min_s: float = 40.0
    """Earliest straight-line closest approach after the start (s)."""
    t_cpa_max_s: float = 80.0
    """Latest straight-line closest approach after the start (s)."""
    miss_min_m: float = 0.0
    """Smallest straight-line miss distance (m)."""
    miss_max_m: float = 150.0
    """Largest straight-line miss distance (m)."""
    post_cpa_s: float = 40.0
    """Time flown past the latest closest approach (s)."""
    start_inside_range: bool = True
    """Keep only encounters whose initial range is within the model's range_max_m."""
    min_closing_mps: float = 5.0
    """Smallest relative speed; slower pairs barely meet and are redrawn."""


def default_sets(n_encounters: int = 100_000, seed: int = 12345) -> list[EncounterSetConfig]:
    """The evaluator's default sets: conflicts (miss under 150 m, closest approach 40-80 s
    ahead) and benign encounters (miss 1500-3000 m)."""
    return [
        EncounterSetConfig("conflict", n_encounters, seed),
        EncounterSetConfig("benign", n_encounters, seed + 1, miss_min_m=1500.0, miss_max_m=3000.0,
                           start_inside_range=False),
    ]


@dataclass
class EncounterSet:
    config: EncounterSetConfig
    initial_states: np.ndarray  # (N, 5)
    noise: np.ndarray  # (3, N, T): bank, ownship speed, intruder speed
    t_cpa_s: np.ndarray
    miss_m: np.ndarray

    @property
    def n_steps(self) -> int:
        return self.noise.shape[2]


def make_encounter_set(cfg: EncounterSetConfig, model: EncounterModel) -> EncounterSet:
    mc = model.config
    rng = np.random.default_rng(cfg.seed)
    n = cfg.n_encounters
    rows = []
    have = 0
    while have < n:
        m = max(2 * (n - have), 1024)
        v_own = rng.uniform(mc.speed_min_mps, mc.speed_max_mps, m)
        v_int = rng.uniform(mc.speed_min_mps, mc.speed_max_mps, m)
        psi = rng.uniform(-np.pi, np.pi, m)
        t_cpa = rng.uniform(cfg.t_cpa_min_s, cfg.t_cpa_max_s, m)
        miss = rng.uniform(cfg.miss_min_m, cfg.miss_max_m, m)
        side = rng.choice([-1.0, 1.0], m)
        vrel = np.stack([v_int * np.cos(psi) - v_own, v_int * np.sin(psi)], axis=1)
        speed = np.linalg.norm(vrel, axis=1)
        ok = speed >= cfg.min_closing_mps
        normal = np.stack([-vrel[:, 1], vrel[:, 0]], axis=1) / np.maximum(speed, 1e-9)[:, None]
        p0 = miss[:, None] * side[:, None] * normal - vrel * t_cpa[:, None]
        r0 = np.linalg.norm(p0, axis=1)
        if cfg.start_inside_range:
            ok &= r0 <= mc.range_max_m
        states = np.stack([r0, np.arctan2(p0[:, 1], p0[:, 0]), psi, v_own, v_int], axis=1)
        rows.append((states[ok], t_cpa[ok], miss[ok]))
        have += int(ok.sum())
    states = np.concatenate([r[0] for r in rows])[:n]
    t_cpa = np.concatenate([r[1] for r in rows])[:n]
    miss = np.concatenate([r[2] for r in rows])[:n]
    n_steps = int(math.ceil((cfg.t_cpa_max_s + cfg.post_cpa_s) / mc.dt_s))
    noise = rng.standard_normal((3, n, n_steps))
    return EncounterSet(cfg, states, noise, t_cpa, miss)


@dataclass
class Rollout:
    min_separation_m: np.ndarray  # (N,)
    actions: np.ndarray  # (T, N) advisory codes
    total_reward: np.ndarray  # (N,) the paper's reward (coherence costs not included)
    states: np.ndarray | None = None  # (T + 1, N, 5) when recorded
    modes: np.ndarray | None = None  # (T + 1, N) advisory modes when recorded


def simulate(advisor: Advisor, model: EncounterModel, initial_states: np.ndarray, noise: np.ndarray,
             record: bool = False, chunk_size: int = 50_000) -> Rollout:
    """Fly every encounter closed loop from COC: advise (the advisor's rule, its mode
    carried from period to period), step the model with the given noise."""
    n = len(initial_states)
    n_steps = noise.shape[2]
    min_sep = np.empty(n)
    actions = np.empty((n_steps, n), dtype=np.int8)
    total_reward = np.zeros(n)
    history = np.empty((n_steps + 1, n, STATE_DIM)) if record else None
    mode_history = np.empty((n_steps + 1, n), dtype=np.int8) if record else None
    for lo in range(0, n, chunk_size):
        hi = min(lo + chunk_size, n)
        states = np.asarray(initial_states[lo:hi], dtype=np.float64)
        modes = np.full(hi - lo, INITIAL_MODE, dtype=np.int64)
        sep = states[:, RANGE].copy()
        if record:
            history[0, lo:hi] = states
            mode_history[0, lo:hi] = modes
        for t in range(n_steps):
            a, modes, _ = advisor.decide(states, modes)
            states, reward, r_sep, _ = model.transition(states, a, noise[0, lo:hi, t], noise[1, lo:hi, t],
                                                        noise[2, lo:hi, t])
            np.minimum(sep, r_sep, out=sep)
            total_reward[lo:hi] += reward
            actions[t, lo:hi] = a
            if record:
                history[t + 1, lo:hi] = states
                mode_history[t + 1, lo:hi] = modes
        min_sep[lo:hi] = sep
    return Rollout(min_sep, actions, total_reward, history, mode_history)


def alert_statistics(actions: np.ndarray) -> dict[str, np.ndarray]:
    """Per-encounter alert metrics from (T, N) advisory codes (T periods, N encounters):
    alerted (any alert), onsets (COC -> alert transitions, the first period counting as after
    COC), alert_periods, reversals (count of turns against the last turn sense), reversal
    (at least one). The one definition the evaluator and the encounter monitor use."""
    actions = np.asarray(actions)
    if actions.ndim == 1:
        actions = actions[:, None]
    alert = IS_ALERT[actions]
    onset = alert.copy()
    onset[1:] &= ~alert[:-1]
    sense = TURN_SENSE[actions]
    last = np.zeros(actions.shape[1], dtype=np.int8)
    reversals = np.zeros(actions.shape[1], dtype=np.int64)
    for t in range(actions.shape[0]):
        s = sense[t]
        reversals += (s != 0) & (last != 0) & (s != last)
        last = np.where(s != 0, s, last)
    return {"alerted": alert.any(axis=0), "onsets": onset.sum(axis=0), "alert_periods": alert.sum(axis=0),
            "reversals": reversals, "reversal": reversals > 0}


def summarize(rollout: Rollout, model: EncounterModel) -> dict[str, float]:
    stats = alert_statistics(rollout.actions)
    sep = rollout.min_separation_m
    return {
        "encounters": int(len(sep)),
        "p_nmac": float(np.mean(sep < model.config.nmac_m)),
        "p_los": float(np.mean(sep < model.config.r_min_m)),
        "alert_rate": float(np.mean(stats["alerted"])),
        "alerts_per_encounter": float(np.mean(stats["onsets"])),
        "reversal_rate": float(np.mean(stats["reversal"])),
        "mean_alert_duration_s": (float(stats["alert_periods"].sum() / stats["onsets"].sum() * model.config.dt_s)
                                  if stats["onsets"].sum() else 0.0),
        "mean_min_separation_m": float(np.mean(sep)),
        "median_min_separation_m": float(np.median(sep)),
        "mean_total_reward": float(np.mean(rollout.total_reward)),
        "advisory_share": [float(v) for v in np.bincount(rollout.actions.ravel(), minlength=NUM_ACTIONS)
                           / rollout.actions.size],
    }


def paired_nmac_test(sep_a: np.ndarray, sep_b: np.ndarray, nmac_m: float) -> dict:
    """McNemar's test of two policies flown on the same encounters and noise: NMACs only
    one of them had (discordant pairs) decide whether their NMAC rates differ."""
    a, b = sep_a < nmac_m, sep_b < nmac_m
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(b & ~a))
    n = only_a + only_b
    z = (only_a - only_b) / math.sqrt(n) if n else 0.0
    p_value = math.erfc(abs(z) / math.sqrt(2.0))
    return {"nmac_a": int(a.sum()), "nmac_b": int(b.sum()), "only_a": only_a, "only_b": only_b,
            "z": round(z, 3), "p_value": p_value, "significant_5pct": bool(p_value < 0.05)}


def _ratio(value: float, reference: float) -> float | None:
    return None if reference == 0 else value / reference


def evaluate_policies(advisors: list[Advisor], model: EncounterModel, sets: list[EncounterSetConfig]) -> dict:
    """Compare advisors on the same encounter sets; COC is always included as reference."""
    from .policy import CocPolicy

    policies = list(advisors)
    if not any(p.name == "COC" for p in policies):
        policies = [Advisor(CocPolicy(model.config))] + policies
    report = {"model_config": model.config.to_dict(),
              "sets": {s.name: dataclasses.asdict(s) for s in sets}, "policies": {}, "paired_nmac": {}}
    for set_cfg in sets:
        encounters = make_encounter_set(set_cfg, model)
        separations = {}
        for policy in policies:
            rollout = simulate(policy, model, encounters.initial_states, encounters.noise)
            separations[policy.name] = rollout.min_separation_m
            summary = summarize(rollout, model)
            summary["coherent"] = policy.space.kind == "coherent"
            summary["coc_margin"] = policy.coc_margin
            report["policies"].setdefault(policy.name, {})[set_cfg.name] = summary
        if set_cfg.name == "conflict":
            names = [p.name for p in policies if p.name != "COC"]
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    report["paired_nmac"][f"{a} vs {b}"] = paired_nmac_test(
                        separations[a], separations[b], model.config.nmac_m)
    coc = report["policies"]["COC"]
    for name, per_set in report["policies"].items():
        if "conflict" in per_set and "conflict" in coc:
            per_set["conflict"]["nmac_risk_ratio"] = _ratio(per_set["conflict"]["p_nmac"], coc["conflict"]["p_nmac"])
            per_set["conflict"]["los_risk_ratio"] = _ratio(per_set["conflict"]["p_los"], coc["conflict"]["p_los"])
        if "benign" in per_set:
            per_set["benign"]["false_alert_rate"] = per_set["benign"]["alert_rate"]
    return report


def format_report(report: dict) -> str:
    names = list(report["policies"])
    rows = [("P(NMAC)", "conflict", "p_nmac", "{:.4f}"),
            ("NMAC risk ratio", "conflict", "nmac_risk_ratio", "{:.4f}"),
            ("P(sep < r_min)", "conflict", "p_los", "{:.4f}"),
            ("LoS risk ratio", "conflict", "los_risk_ratio", "{:.4f}"),
            ("alert rate", "conflict", "alert_rate", "{:.3f}"),
            ("alerts / encounter", "conflict", "alerts_per_encounter", "{:.2f}"),
            ("mean alert length (s)", "conflict", "mean_alert_duration_s", "{:.1f}"),
            ("reversal rate", "conflict", "reversal_rate", "{:.3f}"),
            ("mean min sep (m)", "conflict", "mean_min_separation_m", "{:.0f}"),
            ("false-alert rate", "benign", "false_alert_rate", "{:.3f}"),
            ("benign P(NMAC)", "benign", "p_nmac", "{:.4f}")]
    width = max(12, *(len(n) for n in names))
    lines = ["metric".ljust(22) + " | " + " | ".join(n.rjust(width) for n in names)]
    lines.append("-" * len(lines[0]))
    for label, set_name, key, fmt in rows:
        cells = []
        for n in names:
            value = report["policies"][n].get(set_name, {}).get(key)
            cells.append(("n/a" if value is None else fmt.format(value)).rjust(width))
        lines.append(label.ljust(22) + " | " + " | ".join(cells))
    return "\n".join(lines)
