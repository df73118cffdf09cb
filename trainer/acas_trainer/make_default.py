"""acas-make-default: make the whole shipped default from its documented commands, the
independent steps side by side, and say whether each product is the shipped one bit for bit.

The default node's policy is four products of four commands (docs/results.md):
the coherent score table (a QMDP over the intruder's kind) and the network of both kinds
distilled from its two kinds' tables (the 10-20 m/s band), and the
slow and fast envelope band tables. Only the distillation waits for another step (the
coherent table), so on a machine of two cores they run as two lanes: the coherent table then
the distillation in one, the fast band (the longest) in the other, and the slow band in the
lane that frees first. Each step is the documented command
itself, run as a child process with one thread (its log in the run folder), so what this
makes is what the documented commands make one after the other; a killed run resumes every
step from its checkpoint (--resume).
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from acas_dqn_ros.core.policy import default_table_path, default_weights_path


DEFAULT_DISTILL_CONFIG = "config/distill/coherent_kinds.yaml"
"""The shipped network's recipe: one network of the intruder's two kinds, distilled from the
coherent table's kind solve (the folder with kind_straight/ and kind_turning/)."""


@dataclass
class Step:
    name: str
    """Also its run folder under the output folder."""
    command: list[str]
    """The documented command (its --out and thread count added here)."""
    product: str
    """The file the step makes, relative to its run folder."""
    shipped: Path
    """Where the shipped product is, to compare with."""
    after: tuple[str, ...] = ()
    checkpoint: str = "checkpoint.npz"
    started_s: float = 0.0
    wall_s: float = 0.0
    process: subprocess.Popen | None = field(default=None, repr=False)


def default_steps(out: Path) -> list[Step]:
    """The default's four steps, in the order a free lane takes them (the longest chain first)."""
    table = ["acas-solve-table", "--threads", "1"]
    return [
        Step("table_coherent", table + ["--config", "config/table/coherent.yaml"], "table.npz",
             default_table_path("coherent")),
        Step("table_coherent_fast", table + ["--config", "config/table/coherent_fast.yaml"], "table.npz",
             default_table_path("coherent_fast")),
        Step("distill_coherent", ["acas-distill", "--no-eval", "--config", DEFAULT_DISTILL_CONFIG,
                                  "--table", str(out / "table_coherent")],
             "weights.pt", default_weights_path("coherent"), after=("table_coherent",), checkpoint="checkpoint.pt"),
        Step("table_coherent_slow", table + ["--config", "config/table/coherent_slow.yaml"], "table.npz",
             default_table_path("coherent_slow")),
    ]


def command_of(step: Step, out: Path, resume: bool) -> list[str]:
    """The step's command line: a resumed step continues its own run folder (whose config.yaml
    holds the step's config and thread count)."""
    run = out / step.name
    exe = str(Path(sys.executable).with_name(step.command[0]))
    if resume and (run / step.checkpoint).is_file():
        return [exe, "--resume", str(run)] + [flag for flag in ("--no-eval",) if flag in step.command]
    if run.exists():
        shutil.rmtree(run)
    return [exe] + step.command[1:] + ["--out", str(run)]


def product_digest(path: Path) -> str:
    """SHA-256 of what decides: a table's stored values, a network's tensors (not the records
    of when and where it was made): the checksums the trainers record."""
    if path.suffix == ".npz":
        from acas_dqn_ros.core.table import load_table

        from .distill import table_codes_sha256
        return table_codes_sha256(load_table(path))
    import torch

    from .train import state_dict_sha256
    return state_dict_sha256(torch.load(path, map_location="cpu", weights_only=True)["state_dict"])


def latest_progress(log_path: Path) -> str:
    """The last progress-bar line a step wrote to its log (its rate and ETA), or ''."""
    try:
        with open(log_path, "rb") as fh:
            fh.seek(max(fh.seek(0, 2) - 2048, 0))
            tail = fh.read().decode("utf-8", "replace")
    except OSError:
        return ""
    lines = [line.strip() for line in tail.replace("\r", "\n").split("\n") if line.strip()]
    return lines[-1] if lines else ""


def say(line: str) -> None:
    """A status line, out at once (a log file or a pipe buffers print's lines)."""
    print(line, flush=True)


def run_steps(steps: list[Step], out: Path, lanes: int, resume: bool, log=say,
              status_every_s: float = 30.0) -> float:
    """Run the steps, at most `lanes` at a time, each once its `after` steps are done, and
    every status_every_s log each running step's own progress bar; returns the wall time (s).
    Raises RuntimeError when a step fails (the others are stopped)."""
    pending = list(steps)
    running: list[Step] = []
    done: set[str] = set()
    start = time.monotonic()
    next_status_s = status_every_s
    if resume:
        for step in list(pending):
            if (out / step.name / step.product).is_file():
                pending.remove(step)
                done.add(step.name)
                log(f"{step.name}: made before ({out / step.name / step.product})")
    try:
        while pending or running:
            for step in [s for s in pending if all(a in done for a in s.after)]:
                if len(running) >= lanes:
                    break
                (out / step.name).parent.mkdir(parents=True, exist_ok=True)
                command = command_of(step, out, resume)
                log_file = open(out / f"{step.name}.log", "ab" if resume else "wb")
                step.started_s = time.monotonic()
                step.process = subprocess.Popen(command, stdout=log_file, stderr=subprocess.STDOUT)
                log_file.close()
                pending.remove(step)
                running.append(step)
                log(f"[{time.monotonic() - start:7.1f} s] started {step.name}: {' '.join(command)}")
            time.sleep(1.0)
            if running and time.monotonic() - start >= next_status_s:
                next_status_s += status_every_s
                for step in running:
                    log(f"[{time.monotonic() - start:7.1f} s]   {step.name}: "
                        f"{latest_progress(out / (step.name + '.log')) or 'starting'}")
            for step in list(running):
                code = step.process.poll()
                if code is None:
                    continue
                running.remove(step)
                step.wall_s = time.monotonic() - step.started_s
                if code != 0:
                    raise RuntimeError(f"{step.name} failed (exit {code}); its log: {out / (step.name + '.log')}; "
                                       f"resume with acas-make-default --resume --out {out}")
                done.add(step.name)
                log(f"[{time.monotonic() - start:7.1f} s] done {step.name} in {step.wall_s:.0f} s")
    finally:
        for step in running:
            step.process.terminate()
            step.process.wait()
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="acas-make-default",
        description="Make the shipped default policy (the coherent table, the network distilled from it, the slow "
                    "and fast envelope band tables) by its documented commands, independent steps side by side, "
                    "and compare each product with the shipped one bit for bit. Run at the repository root.")
    parser.add_argument("--out", type=Path, default=Path("runs/make_default"), help="run folder (default: %(default)s)")
    parser.add_argument("--resume", action="store_true", help="continue a killed run in --out from its checkpoints")
    parser.add_argument("--lanes", type=int, default=2,
                        help="steps at a time, one thread each (default: %(default)s, this machine's cores)")
    args = parser.parse_args(argv)
    if not Path(DEFAULT_DISTILL_CONFIG).is_file():
        print("acas-make-default: error: run it at the repository root (config/ not found)", file=sys.stderr)
        return 2
    if args.lanes < 1:
        parser.error("--lanes must be at least 1")
    args.out.mkdir(parents=True, exist_ok=True)
    steps = default_steps(args.out)
    try:
        wall_s = run_steps(steps, args.out, args.lanes, args.resume)
    except RuntimeError as exc:
        print(f"acas-make-default: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"acas-make-default: interrupted; resume with acas-make-default --resume --out {args.out}",
              file=sys.stderr)
        return 130
    print(f"made in {wall_s:.0f} s wall ({wall_s / 60:.1f} min, {args.lanes} lanes); steps summed "
          f"{sum(s.wall_s for s in steps):.0f} s")
    same = True
    for step in steps:
        made = args.out / step.name / step.product
        if step.shipped.is_file():
            equal = product_digest(made) == product_digest(step.shipped)
            same &= equal
            verdict = "the shipped one, bit for bit" if equal else f"DIFFERS from the shipped {step.shipped}"
        else:
            verdict = f"(nothing shipped at {step.shipped} to compare with)"
        print(f"  {step.name:22s} {step.wall_s:6.0f} s  {made}: {verdict}")
    return 0 if same else 3


if __name__ == "__main__":
    sys.exit(main())
