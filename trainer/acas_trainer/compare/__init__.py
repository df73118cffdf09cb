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

import numpy as np
from acas_dqn_ros.core.advisor import DEFAULT_COC_MARGIN, Advisor
from acas_dqn_ros.core.encounter_sets import DEFAULT_MIN_CLOSING_MPS, DEFAULT_POST_CPA_S, default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import (
    QNetworkPolicy,
    default_table_path,
    default_weights_path,
)
from acas_dqn_ros.core.table import ScoreTablePolicy
from acas_dqn_ros.core.weights_file import WeightsFileError

from ..plot import plot_policy_maps
from .figures import (
    agreement,
    conflict_region_states,
    display_path,
    lookup_speed,
    memory_figures,
    policy_codes,
    time_figures,
)
from .plots import plot_agreement, plot_closed_loop, plot_convergence
from .report import write_markdown


def compare(weights: Path, table_path: Path, out: Path, n_encounters: int, n_states: int, seed: int,
            margins: list[float], command: str = "", min_closing_mps: float = DEFAULT_MIN_CLOSING_MPS,
            post_cpa_s: float = DEFAULT_POST_CPA_S) -> dict:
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
    report = evaluate_policies(policies, model, default_sets(n_encounters, seed + 1, min_closing_mps=min_closing_mps,
                                                             post_cpa_s=post_cpa_s))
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
    parser.add_argument("--min-closing-mps", type=float, default=DEFAULT_MIN_CLOSING_MPS, metavar="MPS",
                        help=f"closing-speed floor of the closed-loop sets, as acas-eval's (default {DEFAULT_MIN_CLOSING_MPS:g})")
    parser.add_argument("--post-cpa-s", type=float, default=DEFAULT_POST_CPA_S, metavar="S",
                        help=f"flight past the latest closest approach, as acas-eval's (default {DEFAULT_POST_CPA_S:g})")
    parser.add_argument("--coc-margin", type=float, nargs="+", default=[0.0], metavar="Q",
                        help="closed-loop runs of both policies with these online costs in favour of COC, "
                             "beside the advisory node's default for each policy's kind")
    args = parser.parse_args(argv)
    command = "acas-compare " + " ".join(argv if argv is not None else sys.argv[1:])
    try:
        figures = compare(args.weights, args.table, args.out, args.encounters, args.states, args.seed,
                          [None] + args.coc_margin, command.strip(), args.min_closing_mps, args.post_cpa_s)
    except (WeightsFileError, OSError, ValueError) as exc:
        print(f"acas-compare: error: {exc}", file=sys.stderr)
        return 2
    print((args.out / "compare.md").read_text())
    print(f"report: {args.out / 'compare.md'}")
    problems = missing_figures(figures, args.out)
    for problem in problems:
        print(f"acas-compare: incomplete: {problem}", file=sys.stderr)
    return 1 if problems else 0


def missing_figures(figures: dict, out: Path) -> list[str]:
    """What a comparison that ran lacks: a plot not written, a policy without closed-loop
    figures, an agreement outside 0..1, a figure that is not a number."""
    import math

    problems = [f"{name} not written" for name in ("compare.md", "compare.json", "agreement.png", "closed_loop.png",
                                                   "policy_head_on.png", "policy_crossing.png")
                if not (out / name).is_file()]
    for name, per_set in figures["closed_loop"]["policies"].items():
        p = per_set.get("conflict", {}).get("p_nmac")
        if p is None or not math.isfinite(p):
            problems.append(f"policy {name}: no NMAC probability on the conflict set")
    for region, agree in figures["agreement"].items():
        if not all(0.0 <= v <= 1.0 for v in agree.values() if isinstance(v, float)):
            problems.append(f"agreement in {region} outside 0..1: {agree}")
    for what in ("memory", "time", "lookup_per_s"):
        if any(isinstance(v, float) and not math.isfinite(v) for v in figures[what].values()):
            problems.append(f"{what}: a figure is not a number: {figures[what]}")
    return problems


if __name__ == "__main__":
    sys.exit(main())
