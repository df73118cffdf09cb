"""Plot: the straight kind's margin of the better 10-deg turn over STRAIGHT (mode COC/none),
intruder directly behind at own 10 / intruder 20 m/s, 500 m out, by the relative heading: the
default's kind table, the network before the fold and the rule's three folded seeds (the pick
is the shipped default).
Run: .venv/bin/python docs/results/miss_fold/scripts/plot_margins.py NETWORK_BEFORE.pt OUT.png
(reads runs/table_coherent and runs/missfold_kinds{,_s2,_s3}/folded_s*.pt)
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from acas_trainer.evaluate_cli import load_advisor  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "speed_walk" / "scripts"))
from plot_margins import RANGE_M, margins  # noqa: E402


def main(before: str, out: str) -> None:
    psi = np.linspace(-20.0, 20.0, 161)
    curves = [("the default's kind table", "runs/table_coherent", "k-", 2.0),
              ("network before the fold", before, "C3-", 1.5),
              ("miss fold, seed 1", "runs/missfold_kinds/folded_s1.pt", "C0:", 1.2),
              ("miss fold, seed 2 (the pick, shipped)", "runs/missfold_kinds_s2/folded_s2.pt", "C0-", 2.0),
              ("miss fold, seed 3", "runs/missfold_kinds_s3/folded_s3.pt", "C0--", 1.2)]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for label, path, style, width in curves:
        ax.plot(psi, margins(load_advisor(Path(path)), psi), style, lw=width, label=label)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("relative heading psi (deg), intruder directly behind")
    ax.set_ylabel("better turn - STRAIGHT (value units)")
    ax.set_title(f"Turning from behind, {RANGE_M:.0f} m, own 10 / intruder 20 m/s (straight kind)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot: {out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
