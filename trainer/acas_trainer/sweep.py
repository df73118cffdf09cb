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
import csv
import hashlib
import io
import itertools
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

KINDS = {"table": ("acas_trainer.table_solve", "table.npz"), "train": ("acas_trainer.train", "weights.pt")}
RESULT_FILE = "result.json"
SHIP_BACK_SKIP = ("replay", ".tmp")  # large scratch files stay on the worker


# --------------------------------------------------------------------------- study
@dataclass
class Study:
    name: str
    kind: str
    base_config: Path
    vary: dict
    seeds: list[int]
    search: str = "grid"
    random_points: int = 0
    random_seed: int = 0
    overrides: dict = field(default_factory=dict)
    eval_encounters: int = 20000
    eval_seed: int = 12345
    num_cpus: float = 1.0
    memory_mb: int = 2000
    retries: int = 1
    timeout_s: float = 3600.0
    description: str = ""

    def points(self) -> list[dict]:
        keys = list(self.vary)
        if self.search == "grid":
            for k, v in self.vary.items():
                if not isinstance(v, list) or not v:
                    raise ValueError(f"study {self.name}: a grid needs a non-empty list of values for {k}")
            return [dict(zip(keys, combo)) for combo in itertools.product(*(self.vary[k] for k in keys))]
        rng = np.random.default_rng(self.random_seed)
        out = []
        for _ in range(self.random_points):
            point = {}
            for k, spec in self.vary.items():
                if isinstance(spec, list):
                    point[k] = spec[int(rng.integers(len(spec)))]
                elif "uniform" in spec:
                    point[k] = round(float(rng.uniform(*spec["uniform"])), 6)
                elif "log_uniform" in spec:
                    lo, hi = spec["log_uniform"]
                    point[k] = round(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))), 6)
                else:
                    raise ValueError(f"study {self.name}: {k}: random values need a list, uniform or log_uniform")
            out.append(point)
        return out

    def trials(self) -> list[dict]:
        out = []
        for point in self.points():
            for seed in self.seeds:
                params = {**self.overrides, **point}
                label = ",".join(f"{k.split('.')[-1]}={v}" for k, v in point.items()) + f",seed={seed}"
                digest = hashlib.sha1(json.dumps([self.kind, self.base_config.read_text(), params, seed, self.eval_encounters,
                                                  self.eval_seed], sort_keys=True).encode()).hexdigest()[:8]
                safe = "".join(c if c.isalnum() or c in "=.,-_" else "_" for c in label)
                out.append({"id": f"{safe}__{digest}", "label": label, "point": point, "params": params, "seed": seed,
                            "kind": self.kind, "base_config": str(self.base_config),
                            "base_config_text": self.base_config.read_text(),  # the worker needs no copy of the repo
                            "eval": {"encounters": self.eval_encounters, "seed": self.eval_seed},
                            "timeout_s": self.timeout_s})
        return out


STUDY_FIELDS = {"name", "description", "kind", "base_config", "vary", "seeds", "search", "overrides", "eval",
                "resources", "retries", "timeout_s"}


def load_study(path: Path) -> Study:
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None
    unknown = set(data) - STUDY_FIELDS
    if unknown:
        raise ValueError(f"{path}: unknown field(s) {', '.join(sorted(unknown))}; expected {', '.join(sorted(STUDY_FIELDS))}")
    for key in ("kind", "base_config", "vary"):
        if key not in data:
            raise ValueError(f"{path}: missing field {key!r}")
    if data["kind"] not in KINDS:
        raise ValueError(f"{path}: kind must be one of {', '.join(KINDS)}, got {data['kind']!r}")
    base = Path(data["base_config"])
    if not base.is_absolute():
        root = Path(path).resolve().parents[2]  # config/studies/NAME.yaml -> repository root
        base = (root / base) if (root / base).exists() else (Path(path).resolve().parent / base)
    if not base.is_file():
        raise ValueError(f"{path}: base_config {data['base_config']} not found")
    search = data.get("search", "grid")
    random_points = random_seed = 0
    if isinstance(search, dict):
        random_points, random_seed, search = int(search.get("random", 0)), int(search.get("seed", 0)), "random"
        if random_points < 1:
            raise ValueError(f"{path}: search: random needs a number of points >= 1")
    elif search != "grid":
        raise ValueError(f"{path}: search must be 'grid' or {{random: N, seed: S}}")
    resources = data.get("resources", {}) or {}
    ev = data.get("eval", {}) or {}
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds:
        raise ValueError(f"{path}: seeds must be a non-empty list")
    study = Study(name=str(data.get("name", Path(path).stem)), kind=data["kind"], base_config=base,
                  vary=dict(data["vary"]), seeds=[int(s) for s in seeds], search=search,
                  random_points=random_points, random_seed=random_seed, overrides=dict(data.get("overrides") or {}),
                  eval_encounters=int(ev.get("encounters", 20000)), eval_seed=int(ev.get("seed", 12345)),
                  num_cpus=float(resources.get("num_cpus", 1)), memory_mb=int(resources.get("memory_mb", 2000)),
                  retries=int(data.get("retries", 1)), timeout_s=float(data.get("timeout_s", 3600)),
                  description=str(data.get("description", "")).strip())
    study.trials()  # values that cannot make trials fail here
    return study


# --------------------------------------------------------------------------- trial
def _cli_value(v) -> str:
    return ",".join(str(x) for x in v) if isinstance(v, list) else str(v)


def trial_commands(trial: dict, run_dir: Path, resume: bool) -> list[list[str]]:
    module, policy_file = KINDS[trial["kind"]]
    base = run_dir.parent / "base_config.yaml"
    base.write_text(trial["base_config_text"])
    cmd = [sys.executable, "-m", module, "--config", str(base), "--no-progress", "--seed", str(trial["seed"])]
    if trial["kind"] == "train":
        cmd += (["--resume", str(run_dir)] if resume else ["--out", str(run_dir)]) + ["--no-eval"]
    else:
        cmd += ["--out", str(run_dir)]
    for key, value in trial["params"].items():
        cmd += [f"--{key}", _cli_value(value)]
    ev = trial["eval"]
    evaluate = [sys.executable, "-m", "acas_trainer.evaluate_cli", str(run_dir / policy_file), "--encounters",
                str(ev["encounters"]), "--seed", str(ev["seed"]), "--json", str(run_dir.parent / "eval.json")]
    return [cmd, evaluate]


def _risk_ratio_ci(a: int, n_a: int, b: int, n_b: int) -> tuple[float, float]:
    """95 % interval of p_a / p_b (Katz log method, 0.5 added to empty counts). It treats the
    two sets as independent, which is conservative for the paired encounters flown here."""
    a_, b_ = max(a, 0.5), max(b, 0.5)
    ratio = (a_ / n_a) / (b_ / n_b)
    se = math.sqrt(max(1 / a_ - 1 / n_a + 1 / b_ - 1 / n_b, 0.0))
    return ratio * math.exp(-1.96 * se), ratio * math.exp(1.96 * se)


def metrics_of(eval_report: dict) -> dict:
    names = [n for n in eval_report["policies"] if n != "COC"]
    pol, coc = eval_report["policies"][names[0]], eval_report["policies"]["COC"]
    conflict, benign = pol["conflict"], pol["benign"]
    n = conflict["encounters"]
    a, b = round(conflict["p_nmac"] * n), round(coc["conflict"]["p_nmac"] * n)
    lo, hi = _risk_ratio_ci(a, n, b, n)
    return {"nmac_risk_ratio": conflict["nmac_risk_ratio"], "nmac_risk_ratio_ci_low": lo,
            "nmac_risk_ratio_ci_high": hi, "los_risk_ratio": conflict["los_risk_ratio"],
            "alert_rate": conflict["alert_rate"], "alerts_per_conflict": conflict["alerts_per_encounter"],
            "reversal_rate": conflict["reversal_rate"], "false_alert_rate": benign["false_alert_rate"],
            "mean_alert_duration_s": conflict["mean_alert_duration_s"], "nmac_count": a, "coc_nmac_count": b}


def _zip_dir(path: Path) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(path.rglob("*")):
            if f.is_file() and not any(s in f.name for s in SHIP_BACK_SKIP):
                z.write(f, f.relative_to(path))
    return buf.getvalue()


def _unzip(data: bytes, path: Path) -> None:
    path.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        z.extractall(path)


def _die_with_parent() -> None:
    """In the child: get SIGTERM when the process that started it dies (Linux), so a killed
    driver or Ray worker leaves no trainer writing into a folder a rerun resumes from."""
    try:
        import ctypes
        import signal
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def run_trial(trial: dict, trial_dir: str, driver_host: str, resume_payload: bytes | None = None,
              num_threads: int = 1) -> tuple[dict, bytes | None]:
    """Run one trial; returns (result, folder as zip bytes, or None when it worked in place)."""
    in_place = platform.node() == driver_host
    work = Path(trial_dir) if in_place else Path(tempfile.mkdtemp(prefix="acas_trial_"))
    try:
        if not in_place and resume_payload:
            _unzip(resume_payload, work)
        work.mkdir(parents=True, exist_ok=True)
        run_dir = work / "run"
        policy_file = KINDS[trial["kind"]][1]
        resume = trial["kind"] == "train" and (run_dir / "checkpoint.pt").exists()
        env = {**os.environ, "OMP_NUM_THREADS": str(num_threads), "MKL_NUM_THREADS": str(num_threads)}
        start = time.monotonic()
        timings = []
        with open(work / "trial.log", "a") as log:
            log.write(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} on {platform.node()}: {trial['label']}\n")
            for i, cmd in enumerate(trial_commands(trial, run_dir, resume)):
                if i == 1 and not (run_dir / policy_file).exists():
                    raise RuntimeError(f"no {policy_file} was written")
                log.write("$ " + " ".join(cmd) + "\n")
                log.flush()
                t0 = time.monotonic()
                proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                      preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
                                      timeout=max(1.0, trial["timeout_s"] - (time.monotonic() - start)))
                timings.append(round(time.monotonic() - t0, 2))
                if proc.returncode != 0:
                    raise RuntimeError(f"{Path(cmd[2]).name if cmd[1] == '-m' else cmd[0]} exited with "
                                       f"{proc.returncode}")
        report = json.loads((work / "eval.json").read_text())
        result = {"id": trial["id"], "status": "ok", "trial": trial, "host": platform.node(),
                  "make_s": timings[0], "eval_s": timings[1], "wall_s": round(time.monotonic() - start, 2),
                  **metrics_of(report)}
        summary = run_dir / "summary.json"
        if summary.exists():  # the table solver's own timing
            s = json.loads(summary.read_text())
            result["make_s"] = round(float(s.get("build_s", 0)) + float(s.get("solve_s", 0)), 2) or timings[0]
    except (RuntimeError, OSError, ValueError, KeyError, subprocess.TimeoutExpired) as exc:
        log_path = work / "trial.log"
        tail = log_path.read_text()[-3000:] if log_path.exists() else ""
        result = {"id": trial["id"], "status": "failed", "trial": trial, "host": platform.node(),
                  "error": str(exc), "log_tail": tail}
    (work / RESULT_FILE).write_text(json.dumps(result, indent=2))
    payload = None if in_place else _zip_dir(work)
    if not in_place:
        shutil.rmtree(work, ignore_errors=True)
    return result, payload


# --------------------------------------------------------------------------- driver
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


# -------------------------------------------------------------------------- reports
METRICS = ("nmac_risk_ratio", "los_risk_ratio", "alert_rate", "alerts_per_conflict", "reversal_rate",
           "false_alert_rate", "make_s")


def write_reports(study: Study, results: list[dict], out: Path) -> None:
    params = list(study.vary)
    rows = []
    for r in results:
        row = {k: r["trial"]["point"][k] for k in params}
        row.update({"seed": r["trial"]["seed"], "status": r["status"]})
        for m in ("nmac_risk_ratio", "nmac_risk_ratio_ci_low", "nmac_risk_ratio_ci_high") + METRICS[1:]:
            row[m] = r.get(m, "")
        row["trial"] = r["id"]
        rows.append(row)
    if rows:
        with open(out / "results.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    header = params + ["seed", "NMAC risk ratio [95% CI]", "LoS risk ratio", "alert rate", "alerts/conflict",
                       "reversal rate", "false alert rate", "make time (s)"]
    lines = [f"| {' | '.join(header)} |", "|" + "---|" * len(header)]
    for r in results:
        cells = [str(r["trial"]["point"][k]) for k in params] + [str(r["trial"]["seed"])]
        if r["status"] == "ok":
            cells += [f"{r['nmac_risk_ratio']:.4f} [{r['nmac_risk_ratio_ci_low']:.4f}, {r['nmac_risk_ratio_ci_high']:.4f}]",
                      f"{r['los_risk_ratio']:.3f}", f"{r['alert_rate']:.3f}", f"{r['alerts_per_conflict']:.2f}",
                      f"{r['reversal_rate']:.3f}", f"{r['false_alert_rate']:.3f}", f"{r['make_s']:.0f}"]
        else:
            cells += [f"failed: {r.get('error', '')}"] + [""] * 6
        lines.append(f"| {' | '.join(cells)} |")
    (out / "results.md").write_text(f"# {study.name}\n\n{study.description}\n\n" + "\n".join(lines) + "\n")
    ok = [r for r in results if r["status"] == "ok"]
    if ok:
        plot_study(study, ok, out / "plots")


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
