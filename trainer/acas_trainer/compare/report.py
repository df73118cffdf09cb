"""compare.md: the comparison's figures as a page."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from .figures import CONFLICT_RANGE_M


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
