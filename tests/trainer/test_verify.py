"""acas-verify: known answers on networks built by hand, the MILP against brute force, the
counterexamples against the real network, the VNN-LIB export read back, and the CLI on the
shipped network with the quick property set."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from acas_dqn_ros.core.actions import COC, PSI, STRAIGHT, THETA
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.weights_file import save_weights
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork
from acas_dqn_ros.core.policy import QNetworkPolicy, default_weights_path
from acas_trainer.properties import Property, VerifiablePolicy, load_properties, mirror_box, policy_bounds
from acas_trainer.verify import Case, ReluNetwork, VerifyOptions, hidden_bounds, solve_case_milp
from acas_trainer.verify_cli import verify_property

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "config" / "properties" / "quick.yaml"
NO_SAMPLING = VerifyOptions(time_limit_s=60.0, samples_per_box=0, root_samples=0, milp_max_unstable=50)


def range_switch_network() -> QNetwork:
    """By hand: COC exactly when the range exceeds 1500 m, else STRAIGHT.

    Layer 1: h1 = relu(r), h2 = relu(-r), r = (range - 1500) / 3000 the normalized range;
    layer 2 copies them; Q(COC) = h1 - h2 = r, Q(STRAIGHT) = 0, every turn -1. At 1500 m
    COC and STRAIGHT tie and the argmax takes STRAIGHT (the lower code)."""
    model = EncounterModel(EncounterModelConfig())
    net = QNetwork([2, 2], model.state_mean, model.state_range, n_outputs=6)
    with torch.no_grad():
        for layer in net.linear_layers():
            layer.weight.zero_()
            layer.bias.zero_()
        first, second, out = net.linear_layers()
        first.weight[0, 0], first.weight[1, 0] = 1.0, -1.0
        second.weight[0, 0], second.weight[1, 1] = 1.0, 1.0
        out.weight[COC, 0], out.weight[COC, 1] = 1.0, -1.0
        out.bias[:] = -1.0
        out.bias[STRAIGHT], out.bias[COC] = 0.0, 0.0
    return net


def hand_policy() -> VerifiablePolicy:
    config = EncounterModelConfig()
    return VerifiablePolicy(Advisor(QNetworkPolicy(range_switch_network(), config, name="hand"), coc_margin=0.0))


def prop(box, claim, name="p") -> Property:
    return Property(name, "", {k: tuple(v) for k, v in box.items()}, claim)


def model_bounds():
    m = EncounterModel(EncounterModelConfig())
    return m.state_low, m.state_high


def test_a_property_that_holds_is_proven_and_one_that_fails_gives_the_known_counterexample():
    policy, (low, high) = hand_policy(), model_bounds()
    holds = verify_property(policy, prop({"range_m": [2000, 3000]}, {"advisory_in": ["COC"]}), NO_SAMPLING, low, high)
    assert holds["verdict"] == "proven", holds
    fails = verify_property(policy, prop({"range_m": [1000, 3000]}, {"advisory_in": ["COC"]}), NO_SAMPLING, low, high)
    assert fails["verdict"] == "counterexample" and fails["counterexample"]["found_by"].startswith("MILP"), fails
    cx = fails["counterexample"]
    assert 1000.0 <= cx["state"]["range_m"] <= 1500.0 and cx["advisory"] == "STRAIGHT"
    # it reproduces on the real network and decision rule
    codes, _ = policy.decide(np.array(cx["state_si"]), 0)
    assert codes[0] == STRAIGHT
    # a Q claim on the same network: Q(COC) - Q(STRAIGHT) = (range - 1500) / 3000
    q_holds = verify_property(policy, prop({"range_m": [2400, 3000]},
                                           {"q_difference": {"a": "COC", "b": "STRAIGHT", "at_least": 0.29}}),
                              NO_SAMPLING, low, high)
    q_fails = verify_property(policy, prop({"range_m": [2400, 3000]},
                                           {"q_difference": {"a": "COC", "b": "STRAIGHT", "at_least": 0.31}}),
                              NO_SAMPLING, low, high)
    assert q_holds["verdict"] == "proven" and q_fails["verdict"] == "counterexample"
    assert q_fails["counterexample"]["state"]["range_m"] < 2430.0 + 1e-6


def test_the_milp_agrees_with_brute_force_on_a_random_network():
    rng = np.random.default_rng(4)
    net = ReluNetwork([rng.normal(size=(8, 2)), rng.normal(size=(8, 8)) / 3, rng.normal(size=(1, 8)) / 3],
                      [rng.normal(size=8) / 2, rng.normal(size=8) / 3, np.zeros(1)])
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    g = np.linspace(-1, 1, 801)
    grid = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    best = float(net.forward(grid).max())
    bounds = hidden_bounds(net, lo, hi)
    above = Case(np.array([[1.0]]), np.array([-(best + 0.02)]), "above the max")
    below = Case(np.array([[1.0]]), np.array([-(best - 0.02)]), "near the max")
    assert solve_case_milp(net, bounds, above, lo, hi, 30.0)[0] == "infeasible"
    status, x = solve_case_milp(net, bounds, below, lo, hi, 30.0)
    assert status == "feasible" and net.forward(x[None, :])[0, 0] >= best - 0.02 - 1e-6
    # the bounds are sound: every grid point inside them
    h = grid
    for k, (w, b) in enumerate(zip(net.weights[:-1], net.biases[:-1])):
        z = h @ w.T + b
        assert (z >= bounds.pre[k][0] - 1e-9).all() and (z <= bounds.pre[k][1] + 1e-9).all()
        h = np.maximum(z, 0.0)


def test_every_counterexample_reproduces_on_the_shipped_network():
    advisor = Advisor(QNetworkPolicy.from_file(default_weights_path("coherent")))
    policy = VerifiablePolicy(advisor)
    low, high = policy_bounds(policy)
    props = load_properties([REPO / "config" / "properties" / "acas_xu.yaml"])
    checked = 0
    for p in props:
        if p.name not in ("phi5", "phi9", "phi10"):
            continue
        r = verify_property(policy, p, VerifyOptions(time_limit_s=30.0), low, high)
        assert r["verdict"] == "counterexample", r
        cx = r["counterexample"]
        from acas_dqn_ros.core.advisor import mode_by_name
        codes, q = policy.decide(np.array(cx["state_si"]), mode_by_name(cx["mode"]))
        assert p.violated(codes, q)[0]
        checked += 1
    assert checked == 3


def test_a_box_outside_the_model_and_a_bad_file_are_clear_errors(tmp_path):
    low, high = model_bounds()
    with pytest.raises(ValueError, match="leaves the model's range"):
        prop({"range_m": [2000, 5000]}, {"advisory_in": ["COC"]}).raw_boxes(low, high)
    bad = tmp_path / "bad.yaml"
    bad.write_text("properties:\n  - name: x\n    box: {range_m: [1, 2]}\n    claim: {advisory_is: [COC]}\n")
    with pytest.raises(ValueError, match="claim must be one of"):
        load_properties([bad])
    bad.write_text("properties:\n  - name: x\n    box: {range: [1, 2]}\n    claim: {advisory_in: [COC]}\n")
    with pytest.raises(ValueError, match="unknown box field"):
        load_properties([bad])


def test_angle_intervals_through_180_deg_are_split():
    low, high = model_bounds()
    boxes = prop({"psi_deg": [170, 190], "theta_deg": [-15, -2]}, {"advisory_in": ["COC"]}).raw_boxes(low, high)
    assert len(boxes) == 2
    psi = sorted((float(np.rad2deg(lo[2])), float(np.rad2deg(hi[2]))) for lo, hi in boxes)
    assert psi[0] == pytest.approx((-180.0, -170.0)) and psi[1] == pytest.approx((170.0, 180.0))


def test_vnnlib_export_reads_back_and_means_the_same_on_the_onnx(tmp_path):
    import onnxruntime as ort
    from acas_trainer.vnnlib import case_holds, export_properties, parse_vnnlib

    advisor = Advisor(QNetworkPolicy.from_file(default_weights_path("coherent")))
    policy = VerifiablePolicy(advisor)
    low, high = policy_bounds(policy)
    props = load_properties([QUICK, REPO / "config" / "properties" / "acas_xu.yaml",
                             REPO / "config" / "properties" / "vertical.yaml"])
    props = [p for p in props if "tau_s" in p.box or not p.has_vertical_box]  # a tau box, or co-altitude
    written = export_properties(props, policy, tmp_path, low, high)
    onnx_path = written[0]
    # a network folded by the miss (the shipped default since 2026-12-25): each file has its
    # mirrored side's file, on the mirrored side's ONNX, which answers the mirror images of the
    # states of negative miss
    sides = [("", ort.InferenceSession(str(onnx_path)), False)]
    if policy.mirror_fold is not None:
        sides.append(("__mirrored", ort.InferenceSession(str(tmp_path / f"{onnx_path.name[:-len('.verify.onnx')]}"
                                                                    ".verify.mirrored.onnx")), True))
    rng = np.random.default_rng(0)
    from acas_dqn_ros.core.advisor import MODE_NAMES
    from acas_dqn_ros.core.network import mirror_fold_rows
    n_files = 0
    for p in props:
        for mode in p.mode_codes(policy.kind):
            for k, (lo, hi) in enumerate(p.raw_boxes(low, high)):
                suffix = f"__{MODE_NAMES[mode].replace('/', '_')}" + (f"__box{k}" if len(p.raw_boxes(low, high)) > 1
                                                                       else "")
                states = rng.uniform(lo, hi, size=(400, len(lo)))
                codes, q = policy.decide(states, mode)
                truth = p.violated(codes, q)
                negative = mirror_fold_rows(states) if policy.mirror_fold is not None else np.zeros(len(states), bool)
                for side, session, mirrored in sides:
                    x_lo, x_hi, cases = parse_vnnlib((tmp_path / f"{p.name}{suffix}{side}.vnnlib").read_text())
                    box = mirror_box(lo, hi) if mirrored else (lo, hi)
                    np.testing.assert_allclose(x_lo, box[0], rtol=1e-12)
                    np.testing.assert_allclose(x_hi, box[1], rtol=1e-12)
                    rows = negative if mirrored else ~negative
                    if not rows.any():
                        continue
                    inputs = states[rows].copy()
                    if mirrored:
                        inputs[:, [THETA, PSI]] *= -1.0
                    y = np.vstack([session.run(None, {"state": s[None, :].astype(np.float32)})[0] for s in inputs])
                    vnn_violation = np.zeros(len(inputs), dtype=bool)
                    for case in cases:
                        vnn_violation |= case_holds(case, y)
                    q_onnx = y[:, 6 * mode: 6 * mode + 6]
                    np.testing.assert_allclose(q_onnx, q[rows], rtol=1e-6, atol=2e-5)
                    clear = np.sort(q_onnx, axis=1)[:, -1] - np.sort(q_onnx, axis=1)[:, -2] > 1e-4  # no near-ties
                    assert (vnn_violation[clear] == truth[rows][clear]).all(), p.name + side
                n_files += 1
    assert n_files * len(sides) == sum(w.suffix == ".vnnlib" for w in written)


def test_the_cli_on_the_shipped_network_with_the_quick_set(tmp_path):
    out = tmp_path / "quick.json"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.verify_cli", str(default_weights_path("coherent")),
                           "--properties", str(QUICK), "--json", str(out), "--samples", "20000",
                           "--time-limit-s", "400",
                           "--symmetry-samples", "20000", "--plot", str(tmp_path / "cx.png")],
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    report = json.loads(out.read_text())
    verdicts = {r["name"]: r for r in report["properties"]}
    # what the shipped network gives (README, "Verification"); a retrained network may change it
    expected = {"quick_far_diverging_ahead": "proven", "quick_phi9": "counterexample",
                "quick_far_no_strong_turn_small": "proven"}
    assert set(expected) == {p.name for p in load_properties([QUICK])}
    for name, want in expected.items():
        assert verdicts[name]["verdict"] == want, verdicts[name]
        if want == "proven":
            assert verdicts[name]["sampled_violations"] == 0  # sampling can never contradict a proof
    assert (tmp_path / "cx.png").is_file() == any(r["counterexample"] for r in report["properties"])
    assert 0.5 < report["symmetry"]["agreement"] <= 1.0


def test_the_cli_refuses_a_missing_file_and_a_table_export(tmp_path):
    from acas_dqn_ros.core.policy import default_table_path
    for path, extra, message in ((tmp_path / "missing.pt", [], ""),
                                 (default_table_path("paper"), ["--vnnlib", str(tmp_path / "v")], "no ONNX")):
        proc = subprocess.run([sys.executable, "-m", "acas_trainer.verify_cli", str(path), "--properties", str(QUICK),
                               "--only", "quick_far_diverging_ahead", *extra], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 1 and "acas-verify: error:" in proc.stderr and message in proc.stderr, proc.stderr


def _half_plane_table(tmp_path):
    """By hand: a memoryless table whose Q(COC) is x / 3000 (x ahead of the ownship), Q(STRAIGHT)
    0 and every turn -1: COC exactly ahead (x > 0), STRAIGHT behind."""
    from acas_dqn_ros.core.table import TableGridConfig, load_table, save_table

    grid_config = TableGridConfig(n_xy=9, n_psi=5, n_v_own=2, n_v_int=2)
    model_config = EncounterModelConfig()
    grid = grid_config.grid(model_config)
    x = grid.points()[:, 0].reshape(grid.shape)
    q = np.full(grid.shape + (6,), -1.0, dtype=np.float32)
    q[..., COC] = x / 3000.0
    q[..., STRAIGHT] = 0.0
    path = save_table(tmp_path / "half.npz", q, grid_config, model_config, quantize=False)
    return load_table(path)


def test_a_score_table_is_proven_cell_by_cell_and_its_counterexamples_are_real(tmp_path):
    from acas_dqn_ros.core.table import ScoreTablePolicy
    from acas_trainer.verify_table import VerifiableTable

    table = _half_plane_table(tmp_path)
    policy = VerifiableTable(Advisor(ScoreTablePolicy(table, "half"), coc_margin=0.0))
    low, high = policy_bounds(policy)
    ahead = Property("ahead", "", {"range_m": (1000.0, 3000.0), "theta_deg": (-30.0, 30.0)}, {"advisory_in": ["COC"]})
    wide = Property("wide", "", {"range_m": (1000.0, 3000.0), "theta_deg": (-100.0, 100.0)}, {"advisory_in": ["COC"]})
    behind = Property("behind", "", {"range_m": (500.0, 2000.0), "theta_deg": (150.0, 210.0)},
                      {"advisory_not_in": ["COC"]})
    r = verify_property(policy, ahead, NO_SAMPLING, low, high)
    assert r["verdict"] == "proven", r
    r = verify_property(policy, behind, NO_SAMPLING, low, high)
    assert r["verdict"] == "proven", r
    r = verify_property(policy, wide, NO_SAMPLING, low, high)
    assert r["verdict"] == "counterexample", r
    cx = np.array(r["counterexample"]["state_si"])[None, :]
    assert np.cos(cx[0, 1]) * cx[0, 0] <= 0.0 and r["counterexample"]["advisory"] == "STRAIGHT"
    codes, _, _ = Advisor(ScoreTablePolicy(table), coc_margin=0.0).decide(cx, 0)
    assert codes[0] == STRAIGHT  # the real table and decision rule break the claim there


def test_a_tiny_weights_file_round_trips_through_the_cli(tmp_path):
    """The known-answer network saved as a weights file, checked by the command."""
    path = save_weights(tmp_path / "hand.pt", range_switch_network(), EncounterModelConfig())
    props = tmp_path / "props.yaml"
    props.write_text("properties:\n"
                     "  - {name: far_coc, box: {range_m: [1600, 3000]}, claim: {advisory_in: [COC]}}\n"
                     "  - {name: mid_coc, box: {range_m: [1200, 3000]}, claim: {advisory_in: [COC]}}\n")
    out = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.verify_cli", str(path), "--properties", str(props),
                           "--coc-margin", "0", "--json", str(out), "--vnnlib", str(tmp_path / "vnn")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    r = {p["name"]: p for p in json.loads(out.read_text())["properties"]}
    assert r["far_coc"]["verdict"] == "proven" and r["mid_coc"]["verdict"] == "counterexample"
    assert r["mid_coc"]["counterexample"]["state"]["range_m"] <= 1500.0
    assert (tmp_path / "vnn" / "hand.verify.onnx").is_file() and (tmp_path / "vnn" / "far_coc.vnnlib").is_file()


def test_the_installed_command_shows_its_help():
    proc = subprocess.run([str(Path(sys.executable).parent / "acas-verify"), "--help"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "--vnnlib" in proc.stdout and "--samples" in proc.stdout


def test_vertical_boxes_give_the_tau_the_network_sees():
    """tau over a box of relative altitude and vertical rates (core.vertical's definition), and
    the shipped 3-D policy's vertical properties: beyond its horizon by the decision rule, the
    others on the network."""
    diverging = prop({"h_m": [100, 300], "vz_own_mps": [-3, 0], "vz_int_mps": [0, 3]}, {"advisory_in": ["COC"]})
    assert diverging.tau_interval(30.48) == (np.inf, np.inf)
    closing = prop({"h_m": [100, 130], "vz_own_mps": [0, 0], "vz_int_mps": [-4, -2]}, {"advisory_in": ["COC"]})
    lo, hi = closing.tau_interval(30.0)
    assert lo == pytest.approx(70 / 4) and hi == pytest.approx(100 / 2)
    assert prop({"range_m": [500, 600]}, {"advisory_in": ["COC"]}).tau_interval(30.0) == (0.0, 0.0)
    assert prop({"h_m": [-20, 200]}, {"advisory_in": ["COC"]}).tau_interval(30.0) == (0.0, np.inf)
    advisor = Advisor(QNetworkPolicy.from_file(default_weights_path("coherent")))
    policy = VerifiablePolicy(advisor)
    assert policy.input_dim == 6
    low, high = policy_bounds(policy)
    props = {p.name: p for p in load_properties([REPO / "config" / "properties" / "vertical.yaml"])}
    r = verify_property(policy, props["vertically_separated_diverging"], VerifyOptions(time_limit_s=30.0), low, high)
    assert r["verdict"] == "proven" and "decision rule" in r["notes"][0]
    # the same box claimed to alert is refuted by the rule, not proven
    alerting = prop(props["vertically_separated_diverging"].box, {"advisory_not_in": ["COC"]})
    assert verify_property(policy, alerting, VerifyOptions(time_limit_s=30.0), low, high)["verdict"] == "counterexample"
    r = verify_property(policy, props["head_on_close_vertical_conflict_now"], VerifyOptions(time_limit_s=120.0), low, high)
    assert r["verdict"] == "proven", r


def test_sampling_reads_a_vertical_box_as_the_proof_does():
    """The sampled violations of a property over relative altitude and rates come from tau
    drawn in that box and the decision rule (it was sampled co-altitude, tau 0, and counted
    about 40 % violations of a property the rule proves)."""
    from acas_trainer.verify_cli import sample_violations

    policy = VerifiablePolicy(Advisor(QNetworkPolicy.from_file(default_weights_path("coherent"))))
    low, high = policy_bounds(policy)
    props = {p.name: p for p in load_properties([REPO / "config" / "properties" / "vertical.yaml"])}
    diverging = props["vertically_separated_diverging"]
    assert sample_violations(policy, diverging, 20_000, low, high) == 0  # tau inf: COC, as proven
    alerting = prop(diverging.box, {"advisory_not_in": ["COC"]})
    assert sample_violations(policy, alerting, 20_000, low, high) == 20_000  # and the opposite claim never holds
    co_altitude = prop({k: v for k, v in diverging.box.items() if k != "h_m"} | {"range_m": [400, 600],
                       "theta_deg": [-3, 3], "psi_deg": [177, 180]}, {"advisory_in": ["COC"]})
    assert sample_violations(policy, co_altitude, 5_000, low, high) > 0  # h 0: co-altitude head-on, it alerts


def test_the_documented_vnnlib_command_regenerates_the_exports(tmp_path):
    """The VNN-LIB exports are not tracked: docs/results.md gives the command that writes them.
    That very command (on the small property set CI runs, into a temporary folder) writes the
    ONNX, one VNN-LIB file per property, mode and box piece, and an instances.csv naming them."""
    import csv
    import re
    import shlex

    import yaml

    from tests.conftest import REPO_ROOT

    blocks = re.findall(r"```bash\n(.*?)```", (REPO_ROOT / "docs" / "results.md").read_text(), re.S)
    lines = [line for block in blocks for line in block.splitlines()
             if line.startswith("acas-verify ") and "--vnnlib" in line]
    assert len(lines) == 1, lines
    argv = shlex.split(lines[0])[1:]
    out_dir = Path(argv[argv.index("--vnnlib") + 1])
    assert out_dir.parts[:3] == ("docs", "results", "verification")  # where the results say they are
    argv[argv.index("--vnnlib") + 1] = str(tmp_path / "vnn")
    for flag, value in (("--time-limit-s", "5"), ("--samples", "2000")):
        argv[argv.index(flag) + 1] = value
    quick = REPO_ROOT / "config" / "properties" / "quick.yaml"
    argv += ["--properties", str(quick), "--json", str(tmp_path / "report.json")]
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.verify_cli", *argv], capture_output=True, text=True,
                          timeout=600, cwd=REPO_ROOT)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    vnn = tmp_path / "vnn"
    policy = Path(argv[0])
    assert (vnn / f"{policy.stem}.verify.onnx").is_file()
    with open(vnn / "instances.csv") as f:
        rows = list(csv.reader(f))
    assert rows and all((vnn / onnx).is_file() and (vnn / spec).is_file() for onnx, spec, *_ in rows)
    written = {p.name for p in vnn.glob("*.vnnlib")}
    assert written == {spec for _, spec, *_ in rows}
    names = [p["name"] for p in yaml.safe_load(quick.read_text())["properties"]]
    reported = {p["name"] for p in json.loads((tmp_path / "report.json").read_text())["properties"]}
    for name in names:
        if name in reported:  # a property the policy has (a 2-D one skips the vertical ones)
            assert any(w == f"{name}.vnnlib" or w.startswith(f"{name}__") for w in written), (name, sorted(written))
