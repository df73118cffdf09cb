"""The share of sampled (state, mode) pairs whose best advisory is the table's, over a
distillation's steps, for acas-distill run folders (their distill_log.csv), and their RMSE.
Run: .venv/bin/python docs/results/decision_distill/scripts/plot_agreement.py OUT.png LABEL=RUN ...
"""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out: str, runs: list[str]) -> None:
    fig, (ax_agree, ax_rmse) = plt.subplots(1, 2, figsize=(11, 4))
    for spec in runs:
        label, run = spec.split("=", 1)
        rows = list(csv.DictReader(open(Path(run) / "distill_log.csv")))
        steps = [int(r["step"]) for r in rows]
        ax_agree.plot(steps, [float(r["agreement"]) for r in rows], label=label)
        ax_rmse.plot(steps, [float(r["rmse"]) for r in rows], label=label)
    ax_agree.set(xlabel="step", ylabel="best advisory = the table's (share of pairs)", ylim=(0.5, 1.0),
                 title="agreement with the table, every mode")
    ax_rmse.set(xlabel="step", ylabel="RMSE of the values", yscale="log", title="value fit")
    for ax in (ax_agree, ax_rmse):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
