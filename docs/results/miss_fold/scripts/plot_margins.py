"""Plot: the straight kind's margin of the better 10-deg turn over STRAIGHT (mode COC/none),
intruder directly behind at own 10 / intruder 20 m/s, 500 m out, by the relative heading: the
default's kind table, the network before the fold and the rule's three folded seeds (the pick
is the shipped default).
Run: .venv/bin/python docs/results/miss_fold/scripts/plot_margins.py NETWORK_BEFORE.pt OUT.png
(reads runs/table_coherent and runs/missfold_kinds{,_s2,_s3}/folded_s*.pt)
"""
import sys
from pathlib import Path

import numpy as np
from acas_trainer.evaluate_cli import load_advisor

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "speed_walk" / "scripts"))
from plot_margins import plot  # noqa: E402


def main(before: str, out: str) -> None:
    curves = [("the default's kind table", "runs/table_coherent", "k-", 2.0),
              ("network before the fold", before, "C3-", 1.5),
              ("miss fold, seed 1", "runs/missfold_kinds/folded_s1.pt", "C0:", 1.2),
              ("miss fold, seed 2 (the pick, shipped)", "runs/missfold_kinds_s2/folded_s2.pt", "C0-", 2.0),
              ("miss fold, seed 3", "runs/missfold_kinds_s3/folded_s3.pt", "C0--", 1.2)]
    plot(np.linspace(-20.0, 20.0, 161),
         [(label, load_advisor(Path(path)), style, width) for label, path, style, width in curves], out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
