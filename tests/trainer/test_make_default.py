"""acas-make-default: its steps are the documented commands, its lanes respect the one
dependency, a failed step stops the run and names its log, and a resumed run skips what
was made."""
import sys
import time
from pathlib import Path

import pytest

from acas_trainer.make_default import Step, default_steps, latest_progress, run_steps

REPO = Path(__file__).resolve().parents[2]


def python_step(tmp_path: Path, name: str, seconds: float, after=(), code: int = 0) -> Step:
    """A step that records when it ran, sleeps, writes its product and exits with code."""
    script = (f"import time, pathlib, sys; t0 = time.time(); time.sleep({seconds}); "
              f"out = pathlib.Path(sys.argv[sys.argv.index('--out') + 1]); out.mkdir(parents=True, exist_ok=True); "
              f"(out / 'product').write_text(f'{{t0}} {{time.time()}}'); sys.exit({code})")
    return Step(name, [Path(sys.executable).name, "-c", script], "product", tmp_path / "none", after=tuple(after))


def span(tmp_path: Path, name: str) -> tuple[float, float]:
    start, end = (tmp_path / "out" / name / "product").read_text().split()
    return float(start), float(end)


def test_lanes_run_independent_steps_side_by_side_and_a_dependent_one_after(tmp_path):
    steps = [python_step(tmp_path, "a", 3.0), python_step(tmp_path, "b", 3.0),
             python_step(tmp_path, "c", 0.1, after=("a",))]
    run_steps(steps, tmp_path / "out", lanes=2, resume=False, log=lambda _: None)
    a, b, c = (span(tmp_path, n) for n in "abc")
    assert a[0] < b[1] and b[0] < a[1], "two lanes: a and b overlap"
    assert c[0] >= a[1], "c waits for a"
    assert all(s.wall_s > 0 for s in steps)


def test_one_lane_runs_one_step_at_a_time(tmp_path):
    steps = [python_step(tmp_path, "a", 0.5), python_step(tmp_path, "b", 0.5)]
    run_steps(steps, tmp_path / "out", lanes=1, resume=False, log=lambda _: None)
    a, b = span(tmp_path, "a"), span(tmp_path, "b")
    assert b[0] >= a[1] or a[0] >= b[1]


def test_a_failed_step_stops_the_run_and_names_its_log(tmp_path):
    steps = [python_step(tmp_path, "bad", 0.1, code=4), python_step(tmp_path, "slow", 30.0)]
    start = time.monotonic()
    with pytest.raises(RuntimeError, match=r"bad failed \(exit 4\).*bad\.log"):
        run_steps(steps, tmp_path / "out", lanes=2, resume=False, log=lambda _: None)
    assert time.monotonic() - start < 20, "the other lane is stopped, not waited for"


def test_a_resumed_run_skips_the_steps_it_made(tmp_path):
    steps = [python_step(tmp_path, "a", 0.1)]
    run_steps(steps, tmp_path / "out", lanes=2, resume=False, log=lambda _: None)
    made = (tmp_path / "out" / "a" / "product").read_text()
    lines = []
    run_steps([python_step(tmp_path, "a", 0.1)], tmp_path / "out", lanes=2, resume=True, log=lines.append)
    assert (tmp_path / "out" / "a" / "product").read_text() == made
    assert any("made before" in line for line in lines)


def test_the_default_steps_are_the_documented_commands(tmp_path):
    steps = {s.name: s for s in default_steps(tmp_path)}
    assert set(steps) == {"table_coherent", "distill_coherent", "table_coherent_slow", "table_coherent_fast"}
    for step in steps.values():
        config = step.command[step.command.index("--config") + 1]
        assert (REPO / config).is_file(), config
        if step.command[0] == "acas-solve-table":
            assert step.command[step.command.index("--threads") + 1] == "1"
    distill = steps["distill_coherent"]
    assert distill.after == ("table_coherent",)
    # the network of both kinds reads the kind solve's folder (kind_straight/, kind_turning/ beside table.npz)
    assert distill.command[distill.command.index("--table") + 1] == str(tmp_path / "table_coherent")


def test_the_status_line_is_the_steps_own_latest_progress_bar(tmp_path):
    log = tmp_path / "step.log"
    log.write_text("value iteration:  10%| 10/100 [00:10<01:30, 1.0sweep/s]\r"
                   "value iteration:  20%| 20/100 [00:20<01:20, 1.0sweep/s]\r")
    assert latest_progress(log) == "value iteration:  20%| 20/100 [00:20<01:20, 1.0sweep/s]"
    assert latest_progress(tmp_path / "missing.log") == ""
