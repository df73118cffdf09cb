"""The comparison's PNGs."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from acas_dqn_ros.core.table import ScoreTablePolicy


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
