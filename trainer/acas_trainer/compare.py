"""acas-compare: the DQN against the score-table baseline, measured side by side.

Writes OUT/compare.md with PNGs beside it: memory, solve time against training time,
policy agreement over uniformly random states and over the conflict region, the
closed-loop figures of both on the same encounter sets, and the paper's Fig. 2 and
Fig. 4 policy maps of both.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from acas_dqn_ros.core.actions import IS_ALERT, PSI, RANGE, THETA, TURN_SENSE, V_INT, V_OWN  # noqa: E402
from acas_dqn_ros.core.advisor import DEFAULT_COC_MARGIN, INITIAL_MODE, Advisor  # noqa: E402
from acas_dqn_ros.core.checkpoint import WeightsFileError  # noqa: E402
from acas_dqn_ros.core.evaluate import default_sets, evaluate_policies, format_report  # noqa: E402
from acas_dqn_ros.core.model import EncounterModel  # noqa: E402
from acas_dqn_ros.core.policy import QNetworkPolicy, default_table_path, default_weights_path  # noqa: E402
from acas_dqn_ros.core.table import ScoreTablePolicy  # noqa: E402

from .plot import plot_policy_maps  # noqa: E402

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


def plot_agreement(agree: dict, path: Path) -> Path:
    regions = list(agree)
    metrics = ("advisory", "alert", "sense")
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    width = 0.8 / len(regions)
    for i, region in enumerate(regions):
        values = [agree[region][m] for m in metrics]
        bars = ax.bar(np.arange(len(metrics)) + i * width, values, width, label=region)
        ax.bar_label(bars, fmt="%.2f", fontsize=7)
    ax.set_xticks(np.arange(len(metrics)) + width * (len(regions) - 1) / 2, ["same advisory", "same alert/COC",
                                                                              "same sense (both alert)"])
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("fraction of states")
    ax.set_title("Policy agreement, DQN vs score table")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_closed_loop(report: dict, path: Path) -> Path:
    names = [n for n in report["policies"] if n != "COC"]
    nmac = [report["policies"][n]["conflict"]["nmac_risk_ratio"] for n in names]
    false_alert = [report["policies"][n]["benign"]["alert_rate"] for n in names]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, values, title in ((axes[0], nmac, "NMAC risk ratio (conflicts, lower is safer)"),
                              (axes[1], false_alert, "false-alert rate (benign encounters)")):
        bars = ax.bar(range(len(names)), values, color=["tab:blue" if "table" not in n else "tab:orange" for n in names])
        ax.bar_label(bars, fmt="%.3f", fontsize=8)
        ax.set_xticks(range(len(names)), names, rotation=15, fontsize=8)
        ax.set_title(title, fontsize=10)
    fig.suptitle("Closed loop on the same encounters and noise (blue: DQN, orange: score table)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_convergence(table: ScoreTablePolicy, path: Path) -> Path | None:
    residuals = table.metadata.get("residuals")
    if not residuals:
        return None
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(np.arange(1, len(residuals) + 1), residuals)
    tol = table.metadata.get("solve_config", {}).get("tolerance")
    if tol:
        ax.axhline(tol, color="0.5", ls="--", lw=1, label=f"tolerance {tol:g}")
        ax.legend()
    ax.set_xlabel("value-iteration sweep")
    ax.set_ylabel("Bellman residual max |Q_new - Q|")
    ax.set_title(f"Score-table solve: {table.name}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return f"{value:,}" if isinstance(value, int) else str(value)


def write_markdown(out: Path, figures: dict, report_text: str, pngs: dict[str, Path]) -> Path:
    mem, tim, agree = figures["memory"], figures["time"], figures["agreement"]
    lines = [
        "# DQN vs score table (acas-compare)",
        "",
        f"DQN: `{figures['weights']}`; score table: `{figures['table']}` (grid {figures['table_grid']}).",
        f"Command: `{figures['command']}`; {figures['machine']}.",
        "",
        "## Memory",
        "",
        "| | values | float32 in memory (MB) | file (MB) |",
        "|---|---:|---:|---:|",
        f"| score table | {mem['table_values']:,} Q-values | {mem['table_float32_mb']} | {mem['table_file_mb']} |",
        f"| DQN | {mem['network_parameters']:,} parameters | {mem['network_float32_mb']} | {mem['network_file_mb']} |",
        "",
        f"The table holds {mem['ratio_float32']}x the network's bytes.",
        "",
        "## Making the policy",
        "",
        "| | wall time (s) | notes |",
        "|---|---:|---|",
        f"| score table (value iteration) | {_fmt(tim['table_solve_s'], 1)} | build {_fmt(tim['table_build_s'], 1)} s, "
        f"{tim['table_sweeps']} sweeps, {tim['table_threads']} threads, peak RSS {tim['table_peak_rss_mb']} MB, "
        f"converged: {tim['table_converged']} |",
        f"| network ({tim['dqn_method']}) | {_fmt(tim['dqn_training_s'], 1)} | {_fmt(tim['dqn_updates'])} "
        f"{'steps' if tim['dqn_method'] == 'distillation' else 'updates'} |",
        "",
        "Lookup speed (states per second through the policy's `values`): "
        f"table {figures['lookup_per_s']['table']:,.0f}, DQN {figures['lookup_per_s']['dqn']:,.0f}.",
        "",
        "## Policy agreement (greedy advisories, COC margin 0)",
        "",
        "| states | n | same advisory | same alert/COC | same sense (both alert) | DQN alerts | table alerts |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for region, a in agree.items():
        lines.append(f"| {region} | {a['n_states']:,} | {a['advisory']:.3f} | {a['alert']:.3f} | {a['sense']:.3f} | "
                     f"{a['alert_rate_a']:.3f} | {a['alert_rate_b']:.3f} |")
    lines += [
        "",
        f"Conflict region: range under {CONFLICT_RANGE_M:.0f} m and closing (straight-line range rate < 0).",
        "",
        f"![agreement]({pngs['agreement'].name})",
        "",
        "## Closed loop, same encounters and noise",
        "",
        "```",
        report_text,
        "```",
        "",
        f"![closed loop]({pngs['closed_loop'].name})",
        "",
        "## Policy maps (paper Fig. 2 and Fig. 4)",
        "",
        f"![head-on]({pngs['head_on'].name})",
        "",
        f"![crossing]({pngs['crossing'].name})",
    ]
    if pngs.get("convergence"):
        lines += ["", "## Value-iteration convergence", "", f"![convergence]({pngs['convergence'].name})"]
    path = out / "compare.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def compare(weights: Path, table_path: Path, out: Path, n_encounters: int, n_states: int, seed: int,
            margins: list[float], command: str = "") -> dict:
    out.mkdir(parents=True, exist_ok=True)
    dqn = QNetworkPolicy.from_file(weights, name="dqn")
    table = ScoreTablePolicy.from_file(table_path, name="table")
    if dqn.model_config != table.model_config:
        print("acas-compare: warning: the DQN and the table were made for different encounter models; "
              "comparing in the DQN's", file=sys.stderr)
    model = EncounterModel(dqn.model_config)
    rng = np.random.default_rng(seed)
    regions = {
        "uniform over the state space": model.random_states(n_states, rng),
        "conflict region": conflict_region_states(model, n_states, rng),
    }
    agree = {name: agreement(policy_codes(dqn, s, 0.0), policy_codes(table, s, 0.0)) for name, s in regions.items()}
    probe = regions["uniform over the state space"][:100_000]
    lookup = {"dqn": lookup_speed(dqn, probe), "table": lookup_speed(table, probe)}
    policies = []
    for margin in margins:
        for policy in (dqn, table):
            default = DEFAULT_COC_MARGIN[policy.output_space.kind]
            name = policy.name if margin is None or margin == default else f"{policy.name}+coc{margin:g}"
            if name not in {p.name for p in policies}:
                policies.append(Advisor(policy, margin, name=name))
    t0 = time.perf_counter()
    report = evaluate_policies(policies, model, default_sets(n_encounters, seed + 1))
    eval_s = time.perf_counter() - t0
    pngs = {
        "agreement": plot_agreement(agree, out / "agreement.png"),
        "closed_loop": plot_closed_loop(report, out / "closed_loop.png"),
        "head_on": plot_policy_maps([Advisor(dqn, 0.0), Advisor(table, 0.0)], 180.0, "head-on (paper Fig. 2)",
                                    out / "policy_head_on.png"),
        "crossing": plot_policy_maps([Advisor(dqn, 0.0), Advisor(table, 0.0)], 90.0, "90 deg crossing (paper Fig. 4)",
                                     out / "policy_crossing.png"),
        "convergence": plot_convergence(table, out / "table_convergence.png"),
    }
    figures = {
        "weights": display_path(weights), "table": display_path(table_path),
        "table_grid": "x".join(str(n) for n in table.table.grid.shape),
        "command": command or "acas-compare", "machine": f"{platform.processor() or platform.machine()}, "
                                                           f"{os.cpu_count()} CPUs",
        "memory": memory_figures(dqn, table, weights, table_path),
        "time": time_figures(dqn, table),
        "agreement": agree,
        "lookup_per_s": lookup,
        "closed_loop": report,
        "closed_loop_eval_s": round(eval_s, 1),
    }
    write_markdown(out, figures, format_report(report), pngs)
    (out / "compare.json").write_text(json.dumps(figures, indent=2))
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-compare", description=__doc__.split("\n\n")[0])
    parser.add_argument("--weights", type=Path, default=default_weights_path(), help="DQN weights (default: shipped)")
    parser.add_argument("--table", type=Path, default=default_table_path(), help="score table (default: shipped)")
    parser.add_argument("--out", type=Path, default=Path("runs/compare"), help="folder for compare.md and the PNGs")
    parser.add_argument("--encounters", type=int, default=100_000, help="encounters per closed-loop set")
    parser.add_argument("--states", type=int, default=200_000, help="states per agreement region")
    parser.add_argument("--seed", type=int, default=2024, help="seed of the agreement states and encounter sets")
    parser.add_argument("--coc-margin", type=float, nargs="+", default=[0.0], metavar="Q",
                        help="closed-loop runs of both policies with these online costs in favour of COC, "
                             "beside the advisory node's default for each policy's kind")
    args = parser.parse_args(argv)
    command = "acas-compare " + " ".join(argv if argv is not None else sys.argv[1:])
    try:
        figures = compare(args.weights, args.table, args.out, args.encounters, args.states, args.seed,
                          [None] + args.coc_margin, command.strip())
    except (WeightsFileError, OSError, ValueError) as exc:
        print(f"acas-compare: error: {exc}", file=sys.stderr)
        return 2
    print((args.out / "compare.md").read_text())
    print(f"report: {args.out / 'compare.md'}")
    return 0 if figures else 1


if __name__ == "__main__":
    sys.exit(main())
