"""acas-sweep: trade studies, grids (or seeded random draws) of table solves or training runs,
each evaluated closed loop, run on Ray: a local Ray started inside the command by default,
or a cluster with --address (or RAY_ADDRESS), the same study unchanged.

    acas-sweep --study config/studies/rmin_smoothing_table.yaml --out runs/rmin_smoothing_table

A trial is one point of the study and one seed: `acas-solve-table` or `acas-train` with the
study's base config and the point's values, then `acas-eval` on the study's encounter sets
(the same for every trial). Trials declare their CPUs and memory so Ray packs them. On the
driver's own machine a trial works in its folder under --out (so an interrupted trial
resumes from its checkpoint); on another machine it works in a temporary folder, receives
the partial folder it resumes from, and sends its folder back as bytes: no shared disk is
assumed. A trial that fails is retried once, then reported with its log; rerunning the
command skips finished trials. Results: results.csv, results.md, plots/.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from .driver import run_study
from .study import Study, load_study  # noqa: F401  (the package's API)
from .trial import _unzip, run_trial  # noqa: F401


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-sweep", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--study", type=Path, required=True, help="study YAML (config/studies/*.yaml)")
    parser.add_argument("--out", type=Path, required=True, help="study folder (rerun to resume)")
    parser.add_argument("--address", default=os.environ.get("RAY_ADDRESS"),
                        help="Ray cluster (ray://HOST:PORT or auto; default RAY_ADDRESS, else a local Ray)")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray (default: this machine's)")
    parser.add_argument("--sequential", action="store_true", help="no Ray: run the trials one after another here")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    try:
        study = load_study(args.study)
    except (OSError, ValueError) as exc:
        print(f"acas-sweep: error: {exc}", file=sys.stderr)
        return 2
    trials = study.trials()
    print(f"acas-sweep: {study.name}: {len(study.points())} points x {len(study.seeds)} seeds = {len(trials)} trials "
          f"({study.kind}), {'sequential' if args.sequential else (args.address or 'local Ray')}", flush=True)
    start = time.monotonic()
    results, ran_now = run_study(study, args.out, args.address, args.sequential, not args.no_progress, args.num_cpus)
    wall = time.monotonic() - start
    failed = [r for r in results if r["status"] != "ok"]
    print(f"acas-sweep: {len(results) - len(failed)} ok, {len(failed)} failed in {wall:.1f} s; "
          f"{args.out / 'results.md'}, {args.out / 'results.csv'}, {args.out / 'plots'}")
    (args.out / "timing.json").write_text(json.dumps({"wall_s": round(wall, 2), "sequential": args.sequential,
                                                      "trials": len(results), "trials_run_now": ran_now,
                                                      "cpus": os.cpu_count()}))
    return 3 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
