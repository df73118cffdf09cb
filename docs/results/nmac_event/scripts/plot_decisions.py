"""Plot decisions_mc.py's per-period summary: P(NMAC) of the policy's choice, of the safest and
of the riskiest advisory, in its own model, over the first periods of its overtaking NMACs.
Run: .venv/bin/python docs/results/nmac_event/scripts/plot_decisions.py REPORT.txt OUT.png
"""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PERIOD = re.compile(r"period (\d+): (\d+) decisions; P\(NMAC\) of the choice ([\d.]+), of the safest advisory "
                    r"([\d.]+), of the riskiest ([\d.]+); the choice the Monte Carlo best in (\d+)")


def main(report: str, out: str) -> None:
    rows = [tuple(float(x) for x in m.groups()) for m in map(PERIOD.search, open(report)) if m]
    if not rows:
        raise SystemExit(f"{report}: no per-period lines of decisions_mc.py")
    periods, counts, chosen, safest, riskiest, best = zip(*rows)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.fill_between(periods, safest, riskiest, color="0.85", label="safest to riskiest advisory")
    ax.plot(periods, chosen, "o-", color="C3", label="the policy's choice")
    ax.plot(periods, safest, "--", color="C2", label="the safest advisory")
    for p, c, b, n in zip(periods, chosen, best, counts):
        ax.annotate(f"{int(b)}/{int(n)}", (p, c), textcoords="offset points", xytext=(0, 7), ha="center", fontsize=8)
    ax.set_xlabel("period of the encounter (5 s)")
    ax.set_ylabel("P(NMAC) from this period on\n(the policy's own model)")
    ax.set_ylim(0, 1.05)
    ax.set_title("Overtaking NMACs: each decision scored by Monte Carlo\n(labels: decisions where the choice "
                 "is the Monte Carlo best)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
