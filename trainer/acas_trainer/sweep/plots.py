"""Plots of a study: each metric against each parameter with the seed band, the Pareto front."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .study import Study


def plot_study(study: Study, results: list[dict], plot_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir.mkdir(parents=True, exist_ok=True)
    params = list(study.vary)
    written = []
    shown = ("nmac_risk_ratio", "los_risk_ratio", "alerts_per_conflict", "reversal_rate", "false_alert_rate",
             "make_s")
    for p in params:
        others = [q for q in params if q != p]
        fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
        for ax, metric in zip(axes.ravel(), shown):
            groups: dict[tuple, dict] = {}
            for r in results:
                key = tuple(r["trial"]["point"][q] for q in others)
                groups.setdefault(key, {}).setdefault(r["trial"]["point"][p], []).append(r[metric])
            for key, by_x in sorted(groups.items(), key=lambda kv: [(0, v, "") if isinstance(v, (int, float))
                                                                    else (1, 0, str(v)) for v in kv[0]]):
                xs = sorted(by_x)
                mean = [float(np.mean(by_x[x])) for x in xs]
                lo = [float(np.min(by_x[x])) for x in xs]
                hi = [float(np.max(by_x[x])) for x in xs]
                label = ", ".join(f"{q.split('.')[-1]}={v}" for q, v in zip(others, key)) or None
                line, = ax.plot(xs, mean, marker="o", label=label)
                ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2)
            ax.set_xlabel(p)
            ax.set_ylabel(f"{study.kind} time (s)" if metric == "make_s" else metric.replace("_", " "))
            ax.grid(alpha=0.3)
        if others:
            axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{study.name}: metrics against {p} (line: mean over seeds {study.seeds}, band: min-max)")
        fig.tight_layout()
        path = plot_dir / f"metrics_vs_{p.split('.')[-1]}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    # safety against alerting: the Pareto front (lower is better on both)
    pts = {}
    for r in results:
        key = tuple(r["trial"]["point"][q] for q in params)
        pts.setdefault(key, []).append((r["nmac_risk_ratio"], r["alerts_per_conflict"], r["false_alert_rate"]))
    keys = list(pts)
    means = np.array([np.mean(pts[k], axis=0) for k in keys])
    front = [i for i in range(len(keys)) if not any((means[j, 0] <= means[i, 0]) and (means[j, 2] <= means[i, 2])
                                                    and (means[j, :] != means[i, :]).any() and j != i
                                                    and ((means[j, 0] < means[i, 0]) or (means[j, 2] < means[i, 2]))
                                                    for j in range(len(keys)))]
    fig, ax = plt.subplots(figsize=(8, 6))
    sc = ax.scatter(means[:, 2], means[:, 0], c=means[:, 1], cmap="viridis", s=50, zorder=3)
    fig.colorbar(sc, label="alerts per conflict")
    order = sorted(front, key=lambda i: means[i, 2])
    ax.plot(means[order, 2], means[order, 0], color="red", lw=1.5, label="Pareto front", zorder=2)
    for i, k in enumerate(keys):
        ax.annotate(", ".join(f"{q.split('.')[-1]}={v}" for q, v in zip(params, k)), (means[i, 2], means[i, 0]),
                    fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("false alert rate (benign encounters)")
    ax.set_ylabel("NMAC risk ratio (conflicts)")
    ax.set_title(f"{study.name}: safety against alerting (mean over seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = plot_dir / "pareto.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    written.append(path)
    return written
