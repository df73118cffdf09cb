"""One trial: the solve or training run and its evaluation as subprocesses, in the trial's
folder (resuming from its checkpoint), or in a temporary folder on another machine."""
from __future__ import annotations

import io
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from ..run_folder import CHECKPOINT_NAMES
from .statistics import metrics_of
from .study import KINDS, RESULT_FILE, SHIP_BACK_SKIP


def _cli_value(v) -> str:
    return ",".join(str(x) for x in v) if isinstance(v, list) else str(v)


def trial_commands(trial: dict, run_dir: Path, resume: bool) -> list[list[str]]:
    module, policy_file = KINDS[trial["kind"]]
    base = run_dir.parent / "base_config.yaml"
    base.write_text(trial["base_config_text"])
    cmd = [sys.executable, "-m", module, "--config", str(base), "--no-progress", "--seed", str(trial["seed"])]
    cmd += ["--resume", str(run_dir)] if resume else ["--out", str(run_dir)]
    if trial["kind"] == "train":
        cmd += ["--no-eval"]
    for key, value in trial["params"].items():
        cmd += [f"--{key}", _cli_value(value)]
    ev = trial["eval"]
    evaluate = [sys.executable, "-m", "acas_trainer.evaluate_cli", str(run_dir / policy_file), "--encounters",
                str(ev["encounters"]), "--seed", str(ev["seed"]), "--json", str(run_dir.parent / "eval.json")]
    evaluate += ["--intruders", *ev.get("intruders", ["straight"])]
    for flag in ("min_closing_mps", "post_cpa_s"):
        if flag in ev:
            evaluate += [f"--{flag.replace('_', '-')}", str(ev[flag])]
    if ev.get("traffic"):
        evaluate += ["--traffic", str(ev["traffic"])]
    if ev.get("own_speed_mps") is not None:
        evaluate += ["--own-speed", *(str(v) for v in ev["own_speed_mps"])]
    return [cmd, evaluate]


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
        resume = any((run_dir / name).exists() for name in CHECKPOINT_NAMES)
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
