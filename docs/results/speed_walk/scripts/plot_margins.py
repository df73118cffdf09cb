"""Plot: the straight kind's margin of the better 10-deg turn over STRAIGHT (mode COC/none) with
the intruder directly behind at own 10 / intruder 20 m/s, 500 m out, against the relative heading,
for the default's table, the shipped network and the networks folded by the side of the miss
(miss_fold.py), each on its own kind solve.
Run: .venv/bin/python docs/results/speed_walk/scripts/plot_margins.py OUT.png
(reads runs/table_coherent, runs/table_taper, runs/missfold_kinds and runs/missfold_taper)
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from acas_dqn_ros.core.actions import ACTION_NAMES  # noqa: E402
from acas_dqn_ros.core.advisor import MODE_NAMES  # noqa: E402
from acas_trainer.evaluate_cli import load_advisor  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from miss_fold import folded_advisor  # noqa: E402

STRAIGHT, R10, L10 = (ACTION_NAMES.index(n) for n in ("STRAIGHT", "RIGHT_10", "LEFT_10"))
RANGE_M = 500.0


def margins(advisor, psi_deg: np.ndarray) -> np.ndarray:
    s = np.column_stack([np.full(psi_deg.shape, RANGE_M), np.full(psi_deg.shape, np.pi), np.deg2rad(psi_deg),
                         np.full(psi_deg.shape, 10.0), np.full(psi_deg.shape, 20.0)])
    q = advisor.q_values(s, np.full(len(s), MODE_NAMES.index("COC/none")), kind_share=np.ones(len(s)))
    return np.maximum(q[:, R10], q[:, L10]) - q[:, STRAIGHT]


def main(out: str) -> None:
    psi = np.linspace(-20.0, 20.0, 161)
    curves = [("the default's kind table", load_advisor(Path("runs/table_coherent")), "k-", 2.0),
              ("the taper's kind table", load_advisor(Path("runs/table_taper")), "k:", 2.0),
              ("shipped network", load_advisor(Path("acas_dqn_ros/acas_dqn_ros/weights/acas_dqn_coherent.pt")),
               "C3-", 1.5),
              ("miss fold, default's solve", folded_advisor("runs/missfold_kinds/weights.pt"), "C0-", 1.5),
              ("miss fold, taper solve", folded_advisor("runs/missfold_taper/weights.pt"), "C0:", 1.5)]
    plot(psi, curves, out)


def plot(psi: np.ndarray, curves: list, out: str) -> None:
    """The margins of each (label, advisor, line style, line width) by the relative heading psi (deg)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for label, advisor, style, width in curves:
        ax.plot(psi, margins(advisor, psi), style, lw=width, label=label)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("relative heading psi (deg), intruder directly behind")
    ax.set_ylabel("better turn - STRAIGHT (value units)")
    ax.set_title(f"Turning from behind, {RANGE_M:.0f} m, own 10 / intruder 20 m/s (straight kind)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot: {out}")


if __name__ == "__main__":
    main(sys.argv[1])
