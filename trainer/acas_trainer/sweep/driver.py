"""The study driver: skip finished trials, run the rest sequentially or on Ray (local or a
cluster), retry failures once, then write the reports."""
from __future__ import annotations

import json
import os
import platform
import sys
from pathlib import Path

from .report import write_reports
from .study import RESULT_FILE, Study
from .trial import _unzip, _zip_dir, run_trial


def _finished(trial_dir: Path, trial: dict) -> dict | None:
    path = trial_dir / RESULT_FILE
    if not path.exists():
        return None
    result = json.loads(path.read_text())
    return result if result.get("status") == "ok" and result.get("trial", {}).get("id") == trial["id"] else None


def run_study(study: Study, out: Path, address: str | None = None, sequential: bool = False,
              progress: bool = True, max_cpus: int | None = None) -> tuple[list[dict], int]:
    """Run the study's unfinished trials; returns (every trial's result, how many ran now)."""
    from tqdm import tqdm

    out.mkdir(parents=True, exist_ok=True)
    trials = study.trials()
    (out / "study.json").write_text(json.dumps({"name": study.name, "kind": study.kind, "trials": len(trials),
                                                "base_config": str(study.base_config), "vary": study.vary,
                                                "seeds": study.seeds}, indent=2))
    results: dict[str, dict] = {}
    todo = []
    for t in trials:
        done = _finished(out / "trials" / t["id"], t)
        if done:
            results[t["id"]] = done
        else:
            todo.append(t)
    host = platform.node()
    threads = max(1, int(study.num_cpus))
    bar = tqdm(total=len(trials), initial=len(results), unit="trial", disable=not progress, dynamic_ncols=True,
               desc=study.name, file=sys.stderr)
    failed = 0
    attempts = {t["id"]: 0 for t in todo}

    def accept(result: dict, payload: bytes | None) -> bool:
        """Store a trial's outcome; True when it is final (ok, or failed past its retries)."""
        nonlocal failed
        trial_dir = out / "trials" / result["id"]
        if payload is not None:
            _unzip(payload, trial_dir)
        attempts[result["id"]] += 1
        if result["status"] == "ok" or attempts[result["id"]] > study.retries:
            results[result["id"]] = result
            if result["status"] != "ok":
                failed += 1
                tqdm.write(f"acas-sweep: trial {result['trial']['label']} failed: {result['error']} "
                           f"(log: {trial_dir / 'trial.log'})", file=sys.stderr)
            bar.update(1)
            return True
        tqdm.write(f"acas-sweep: trial {result['trial']['label']} failed ({result['error']}); retrying",
                   file=sys.stderr)
        return False

    if sequential:
        for t in todo:
            while True:
                bar.set_postfix_str(f"running 1, failed {failed}")
                if accept(*run_trial(t, str(out / "trials" / t["id"]), host, num_threads=threads)):
                    break
    elif todo:
        import ray

        # a local Ray stays on the loopback interface
        init = {"address": address} if address else {"num_cpus": max_cpus or os.cpu_count(),
                                                        "include_dashboard": False, "_node_ip_address": "127.0.0.1"}
        ray.init(**init, log_to_driver=False, configure_logging=True, logging_level="warning")
        try:
            remote = ray.remote(num_cpus=study.num_cpus, memory=study.memory_mb * 2 ** 20,
                                max_retries=1)(run_trial)  # max_retries: a worker that dies is rerun by Ray

            def submit(t):
                trial_dir = out / "trials" / t["id"]
                payload = _zip_dir(trial_dir) if trial_dir.exists() else None
                return remote.remote(t, str(trial_dir), host, payload, threads)

            pending = {submit(t): t for t in todo}
            while pending:
                busy = ray.cluster_resources().get("CPU", 0) - ray.available_resources().get("CPU", 0)
                running = min(len(pending), int(round(busy / study.num_cpus)))
                bar.set_postfix_str(f"running {running}, queued {len(pending) - running}, failed {failed}")
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=5.0)
                for ref in ready:
                    t = pending.pop(ref)
                    try:
                        result, payload = ray.get(ref)
                    except Exception as exc:  # the worker died twice (Ray's own retry spent)
                        result, payload = {"id": t["id"], "status": "failed", "trial": t, "error": repr(exc),
                                           "log_tail": ""}, None
                    if not accept(result, payload):
                        pending[submit(t)] = t
        finally:
            ray.shutdown()
    bar.close()
    ordered = [results[t["id"]] for t in trials if t["id"] in results]
    write_reports(study, ordered, out)
    return ordered, len(todo)
