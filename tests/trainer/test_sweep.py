"""acas-sweep: a tiny study end to end on a local Ray, rerun skips what is done, a failing
trial is retried once and reported, not fatal; the sequential runner gives the same results."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from acas_trainer.sweep import load_study

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "config" / "studies" / "tiny.yaml"


def sweep(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "acas_trainer.sweep", "--no-progress", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def rows(out: Path) -> list[dict]:
    with open(out / "results.csv") as f:
        return list(csv.DictReader(f))


def test_a_tiny_study_runs_on_local_ray_and_a_rerun_skips_it(tmp_path):
    out = tmp_path / "tiny"
    proc = sweep("--study", TINY, "--out", out, "--num-cpus", 2)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    got = rows(out)
    assert [r["model.r_min_m"] for r in got] == ["300", "500"] and all(r["status"] == "ok" for r in got)
    for r in got:
        lo, mid, hi = (float(r[k]) for k in ("nmac_risk_ratio_ci_low", "nmac_risk_ratio", "nmac_risk_ratio_ci_high"))
        assert 0 < lo <= mid <= hi
        result = json.loads((out / "trials" / r["trial"] / "result.json").read_text())
        assert result["host"] and (out / "trials" / r["trial"] / "run" / "table.npz").is_file()
    assert (out / "plots" / "metrics_vs_r_min_m.png").is_file() and (out / "plots" / "pareto.png").is_file()
    assert "| 300 | 0 |" in (out / "results.md").read_text()
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("trials/*/result.json")}
    again = sweep("--study", TINY, "--out", out, "--num-cpus", 2)
    assert again.returncode == 0, again.stderr[-3000:]
    assert json.loads((out / "timing.json").read_text())["trials_run_now"] == 0
    assert {p: p.stat().st_mtime_ns for p in out.glob("trials/*/result.json")} == stamps
    # the same trials without Ray: the table solve is deterministic, so the figures agree
    seq = tmp_path / "seq"
    proc = sweep("--study", TINY, "--out", seq, "--sequential")
    assert proc.returncode == 0, proc.stderr[-3000:]
    for a, b in zip(got, rows(seq)):
        assert a["nmac_risk_ratio"] == b["nmac_risk_ratio"] and a["false_alert_rate"] == b["false_alert_rate"]


def test_a_failing_trial_is_retried_then_reported_and_the_rest_finishes(tmp_path):
    study = tmp_path / "bad.yaml"
    study.write_text(TINY.read_text().replace("model.r_min_m: [300, 500]", "model.r_min_m: [400, -1]")
                     .replace("base_config: config/table/coherent.yaml",
                              f"base_config: {REPO / 'config' / 'table' / 'coherent.yaml'}"))
    out = tmp_path / "bad"
    proc = sweep("--study", study, "--out", out, "--num-cpus", 2)
    assert proc.returncode == 3, proc.stdout[-2000:] + proc.stderr[-3000:]
    got = {r["model.r_min_m"]: r for r in rows(out)}
    assert got["400"]["status"] == "ok" and got["-1"]["status"] == "failed"
    failed = json.loads((out / "trials" / got["-1"]["trial"] / "result.json").read_text())
    assert "r_min_m" in failed["log_tail"] and "exited with 2" in failed["error"]
    log = (out / "trials" / got["-1"]["trial"] / "trial.log").read_text()
    assert log.count("# ") >= 2  # tried twice
    assert "failed" in proc.stderr and "r_min_m=-1" in proc.stderr
    assert "failed:" in (out / "results.md").read_text()


def test_bad_studies_are_clear_errors(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text("kind: table\nbase_config: nowhere.yaml\nvary: {model.r_min_m: [1]}\n")
    with pytest.raises(ValueError, match="base_config"):
        load_study(study)
    study.write_text(f"kind: fly\nbase_config: {TINY}\nvary: {{}}\n")
    with pytest.raises(ValueError, match="kind must be one of"):
        load_study(study)
    study.write_text(f"kind: table\nbase_config: {REPO / 'config/table/coherent.yaml'}\nvary: {{a: 1}}\nsearch: grid\n")
    with pytest.raises(ValueError, match="non-empty list"):
        load_study(study)
    proc = sweep("--study", study, "--out", tmp_path / "o")
    assert proc.returncode == 2 and "acas-sweep: error:" in proc.stderr


def test_random_search_is_seeded():
    study = load_study(TINY)
    study.search, study.random_points, study.random_seed = "random", 4, 7
    study.vary = {"model.r_min_m": {"uniform": [300, 700]}, "model.smoothing_c_m": {"log_uniform": [25, 200]}}
    a, b = study.points(), study.points()
    assert a == b and len(a) == 4 and all(300 <= p["model.r_min_m"] <= 700 for p in a)


def test_an_interrupted_training_trial_resumes_from_its_checkpoint(tmp_path):
    import os
    import signal
    import time

    study = tmp_path / "train.yaml"
    study.write_text(f"""kind: train
base_config: {REPO / 'config' / 'train' / 'coherent.yaml'}
overrides: {{total_updates: 4000, hidden_sizes: [16, 16], replay_initial_samples: 1000, replay_capacity: 4000,
            batch_size: 64, n_successors: 4, target_update_every: 200, epsilon_decay_samples: 3000,
            log_every_updates: 50, checkpoint_every_s: 0.5, eval_encounters: 0, torch_threads: 1}}
vary: {{model.r_min_m: [500]}}
seeds: [0]
eval: {{encounters: 1000, seed: 12345}}
""")
    out = tmp_path / "out"
    driver = subprocess.Popen([sys.executable, "-m", "acas_trainer.sweep", "--no-progress", "--sequential", "--study",
                               str(study), "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 300
    while not list(out.glob("trials/*/run/checkpoint.pt")):
        assert driver.poll() is None and time.monotonic() < deadline, driver.stdout.read().decode()[-3000:]
        time.sleep(0.2)
    os.kill(driver.pid, signal.SIGTERM)  # the driver dies mid-training; its trainer must die with it
    driver.wait(timeout=60)
    assert not list(out.glob("trials/*/result.json"))
    proc = sweep("--study", study, "--out", out, "--sequential")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    trial = next(out.glob("trials/*"))
    log = (trial / "trial.log").read_text()
    assert "--resume" in log and "resumed" in log, log[-3000:]
    assert json.loads((trial / "result.json").read_text())["status"] == "ok"


def test_a_trial_on_another_machine_sends_its_folder_back_as_bytes(tmp_path):
    """The cluster path, without a cluster: a worker whose host is not the driver's works in
    a temporary folder and returns it zipped; the driver's folder is not touched."""
    from acas_trainer.sweep import _unzip, run_trial

    trial = load_study(TINY).trials()[0]
    driver_dir = tmp_path / "driver" / trial["id"]
    result, payload = run_trial(trial, str(driver_dir), driver_host="another-host")
    assert result["status"] == "ok", result
    assert payload and not driver_dir.exists()
    _unzip(payload, driver_dir)
    assert (driver_dir / "result.json").is_file() and (driver_dir / "run" / "table.npz").is_file()
    assert json.loads((driver_dir / "result.json").read_text())["nmac_risk_ratio"] == result["nmac_risk_ratio"]


def test_the_installed_command_shows_its_help():
    proc = subprocess.run([str(Path(sys.executable).parent / "acas-sweep"), "--help"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "--address" in proc.stdout and "--sequential" in proc.stdout


def test_a_study_flies_each_trial_against_the_intruder_models_it_names(tmp_path):
    """eval: intruders: every trial's policy against each named intruder model; the figures
    are the evaluator's for that model (a turning intruder is harder than a straight one for a
    table solved for the straight one)."""
    study = tmp_path / "turns.yaml"
    study.write_text(TINY.read_text().replace("model.r_min_m: [300, 500]", "model.intruder_bank_noise_deg: [0]")
                     .replace("eval: {encounters: 2000, seed: 12345}",
                              "eval: {encounters: 4000, seed: 12345, intruders: [straight, random_turn_10deg]}")
                     .replace("base_config: config/table/coherent.yaml",
                              f"base_config: {REPO / 'config' / 'table' / 'coherent.yaml'}")
                     .replace("overrides: {", "overrides: {model.nmac_penalty: 0, "))
    assert load_study(study).eval_intruders == ["straight", "random_turn_10deg"]
    out = tmp_path / "turns"
    proc = sweep("--study", study, "--out", out, "--sequential")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    (row,) = rows(out)
    trial = out / "trials" / row["trial"]
    report = json.loads((trial / "eval.json").read_text())
    assert list(report["intruder_models"]) == ["straight", "random_turn_10deg"]
    turning = report["intruder_models"]["random_turn_10deg"]["policies"]
    name = next(n for n in turning if n != "COC")
    assert float(row["random_turn_10deg.nmac_risk_ratio"]) == turning[name]["conflict"]["nmac_risk_ratio"]
    assert float(row["random_turn_10deg.nmac_risk_ratio"]) > float(row["nmac_risk_ratio"])
    assert "random_turn_10deg: NMAC RR / reversals / false alerts" in (out / "results.md").read_text()


def test_the_eval_block_sets_the_evaluators_sets_and_the_trial_ids_follow(tmp_path):
    """A study's eval block may name acas-eval's set choices: they reach the trial's acas-eval
    command, and a trial flown on other sets has another id (no cached result is reused)."""
    from acas_trainer.sweep.trial import trial_commands
    flagged = TINY.read_text().replace("eval: {encounters: 2000, seed: 12345}",
                                       "eval: {encounters: 2000, seed: 12345, min_closing_mps: 5, post_cpa_s: 40}")
    flagged = flagged.replace("base_config: config/", f"base_config: {REPO}/config/")
    before = tmp_path / "before.yaml"
    before.write_text(flagged)
    assert "min_closing_mps: 5" in before.read_text()
    now, then = load_study(TINY).trials()[0], load_study(before).trials()[0]
    assert now["eval"]["min_closing_mps"] == 1.0 and now["eval"]["post_cpa_s"] == 160.0
    assert then["eval"]["min_closing_mps"] == 5.0 and then["eval"]["post_cpa_s"] == 40.0
    assert now["id"] != then["id"] and now["label"] == then["label"]
    evaluate = trial_commands(then, tmp_path / "run", resume=False)[1]
    assert evaluate[evaluate.index("--min-closing-mps") + 1] == "5.0"
    assert evaluate[evaluate.index("--post-cpa-s") + 1] == "40.0"


def test_the_eval_block_can_fly_another_traffic_class_and_ownship_speeds(tmp_path):
    from acas_trainer.sweep.trial import trial_commands
    text = TINY.read_text().replace("base_config: config/", f"base_config: {REPO}/config/")
    wide = tmp_path / "wide.yaml"
    wide.write_text(text.replace("eval: {encounters: 2000, seed: 12345}",
                                 "eval: {encounters: 2000, seed: 12345, traffic: slow, own_speed_mps: [8, 30]}"))
    now, wide_trial = load_study(TINY).trials()[0], load_study(wide).trials()[0]
    assert "traffic" not in now["eval"] and "own_speed_mps" not in now["eval"]
    assert wide_trial["eval"]["traffic"] == "slow" and wide_trial["eval"]["own_speed_mps"] == [8.0, 30.0]
    assert wide_trial["id"] != now["id"]
    evaluate = trial_commands(wide_trial, tmp_path / "run", resume=False)[1]
    assert evaluate[evaluate.index("--traffic") + 1] == "slow"
    assert evaluate[evaluate.index("--own-speed") + 1:evaluate.index("--own-speed") + 3] == ["8.0", "30.0"]
    for bad in ("traffic: jets", "own_speed_mps: [30, 8]"):
        wide.write_text(text.replace("eval: {encounters: 2000, seed: 12345}", f"eval: {{encounters: 2000, {bad}}}"))
        with pytest.raises(ValueError, match="traffic|own_speed_mps"):
            load_study(wide)
