"""acas-verify: prove safety properties of a network policy over whole boxes of states, or
find a counterexample (a concrete state, re-run through the network), or say unknown at a
time limit. Exact for ReLU networks: bound propagation, input splitting and a MILP per
remaining box solved with HiGHS (see acas_trainer.verify).

    acas-verify acas_dqn_ros/weights/acas_dqn_coherent.pt
    acas-verify POLICY --properties config/properties/quick.yaml --json out.json
    acas-verify POLICY --vnnlib DIR     # the properties as VNN-LIB, with the ONNX they refer to
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, COC, MIRROR_ACTION, NUM_ACTIONS, PSI, STATE_DIM, THETA
from acas_dqn_ros.core.advisor import MIRROR_MODE, MODE_NAMES, NUM_MODES
from acas_dqn_ros.core.model import EncounterModel
from tqdm import tqdm

from .evaluate_cli import load_advisor
from .properties import (Property, VerifiablePolicy, default_property_files, load_properties, mode_label,
                         policy_bounds)
from .verify import VerifyOptions, verify_box
from .verify_table import VerifiableTable, verify_table_box


def _state_dict(raw: np.ndarray) -> dict:
    out = {"range_m": round(float(raw[0]), 3), "theta_deg": round(float(np.rad2deg(raw[1])), 4),
           "psi_deg": round(float(np.rad2deg(raw[2])), 4), "v_own_mps": round(float(raw[3]), 4),
           "v_int_mps": round(float(raw[4]), 4)}
    if len(raw) > STATE_DIM:
        out["tau_s"] = round(float(raw[STATE_DIM]), 4)
    return out


def _by_decision_rule(prop: Property, mode_labels: list[str], tau: tuple[float, float], start: float) -> dict:
    """Beyond the vertical horizon the decision rule gives COC whatever the network says: the
    verdict is whether COC satisfies the claim."""
    violating = COC in prop.violating_advisories()
    if prop.claim_kind not in ("advisory_in", "advisory_not_in"):
        verdict, note = "unknown", "no Q beyond the vertical horizon (the decision rule gives COC)"
    else:
        verdict = "counterexample" if violating else "proven"
        note = f"by the decision rule: tau >= {tau[0]:.3g} s, beyond the vertical horizon: COC"
    return {"name": prop.name, "claim": prop.claim_text(), "description": prop.description,
            "adapted_from": prop.adapted_from, "box": {k: list(v) for k, v in prop.box.items()},
            "modes": mode_labels, "verdict": verdict,
            "counterexample": {"state": {"tau_s": tau[0]}, "advisory": "COC", "found_by": "decision rule"}
            if verdict == "counterexample" else None, "time_s": round(time.monotonic() - start, 3), "boxes": 0,
            "milps": 0, "pieces": 0, "pieces_proven": 0, "proven_volume_fraction": None, "notes": [note]}


def verify_property(policy: VerifiablePolicy, prop: Property, options: VerifyOptions, low, high) -> dict:
    start = time.monotonic()
    deadline = start + options.time_limit_s
    verdict, counterexample, notes = "proven", None, []
    boxes = milps = 0
    tau = None
    if policy.input_dim > STATE_DIM:  # altitude-aware: the network sees tau up to its horizon
        mc = policy.advisor.model_config
        tau_lo, tau_hi = prop.tau_interval(mc.vertical_threshold_m)
        if tau_lo > mc.tau_max_s:
            return _by_decision_rule(prop, [mode_label(policy, m) for m in prop.mode_codes(policy.kind)],
                                     (tau_lo, tau_hi), start)
        if tau_hi > mc.tau_max_s:
            notes.append(f"tau above {mc.tau_max_s:g} s: COC by the decision rule"
                         + (" (violates the claim)" if COC in prop.violating_advisories() else ""))
        tau = (tau_lo, min(tau_hi, mc.tau_max_s))
    pieces = [(mode, lo, hi) for mode in prop.mode_codes(policy.kind) for lo, hi in prop.raw_boxes(low, high, tau)]
    proven_pieces, proven_volume, total_volume = 0, 0.0, 0.0
    table = isinstance(policy, VerifiableTable)
    for mode, lo, hi in pieces:
        span = (hi - lo) / np.maximum(high - low, 1e-12) if table else policy.to_norm(hi) - policy.to_norm(lo)
        volume = float(np.prod(np.maximum(span, 1e-12)))
        total_volume += volume
        if table:
            q_matrix, q_offset = policy.q_map(mode)

            def raw_violation(raw, mode=mode):
                codes, q = policy.decide(np.atleast_2d(raw), mode)
                return prop.violated(codes, q)

            t = verify_table_box(policy, prop.cases(q_matrix, q_offset), lo, hi, raw_violation, options.table_depth,
                                 options.tolerance, deadline, seed=options.seed)
            boxes += t["pieces"]
            r_verdict, r_note, r_fraction = t["verdict"], t["note"], t["proven_fraction"] or 0.0
            raw_cx, found_by = t.get("state"), "a piece's corner or centre, through the decision rule"
        else:
            r_verdict, r_note, r_fraction, raw_cx, found_by = "proven", "", 1.0, None, ""
            for branch in policy.branches(mode, lo, hi):  # a folded network: both sides' MLP problems
                def is_violation(x_norm, mode=mode, branch=branch):  # the real policy at the real states
                    codes, q = policy.decide(branch.to_state(x_norm), mode)
                    return prop.violated(codes, q)

                r = verify_box(policy.network, prop.cases(branch.q_matrix, branch.q_offset),
                               policy.to_norm(branch.raw_lo), policy.to_norm(branch.raw_hi), is_violation, options,
                               deadline, lift=policy.lift if policy.closest_approach else None, meets=branch.meets)
                boxes, milps = boxes + r.boxes, milps + r.milps
                side = " (the mirrored side)" if branch.mirrored else ""
                if r.note:
                    r_note = "; ".join(n for n in (r_note, r.note + side) if n)
                r_fraction = max(0.0, r_fraction + r.proven_fraction - 1.0)  # the unproven parts add up at worst
                if r.verdict == "counterexample":
                    r_verdict, raw_cx = "counterexample", branch.to_state(r.counterexample)[0]
                    found_by = ("search (random states, gradient ascent)" if r.case == "sampled"
                                else f"MILP ({r.case})") + side
                    break
                if r.verdict == "unknown":
                    r_verdict = "unknown"
        proven_volume += r_fraction * volume
        if r_note:
            notes.append(f"{mode_label(policy, mode)}: {r_note}")
        if r_verdict == "counterexample":
            raw = raw_cx
            codes, q = policy.decide(raw, mode)
            verdict = "counterexample"
            counterexample = {"state": _state_dict(raw), "state_si": [float(v) for v in raw],
                              "mode": mode_label(policy, mode), "advisory": ACTION_NAMES[int(codes[0])],
                              "q_values": {ACTION_NAMES[a]: round(float(q[0, a]), 6) for a in range(NUM_ACTIONS)},
                              "found_by": found_by}
            break
        if r_verdict == "unknown":
            verdict = "unknown"
            if time.monotonic() > deadline:
                break
        else:
            proven_pieces += 1
    return {"name": prop.name, "claim": prop.claim_text(), "description": prop.description,
            "adapted_from": prop.adapted_from, "box": {k: list(v) for k, v in prop.box.items()},
            "modes": [mode_label(policy, m) for m in prop.mode_codes(policy.kind)], "verdict": verdict,
            "counterexample": counterexample, "time_s": round(time.monotonic() - start, 3), "boxes": boxes,
            "milps": milps, "pieces": len(pieces), "pieces_proven": proven_pieces,
            "proven_volume_fraction": round(proven_volume / total_volume, 4) if verdict == "unknown" else None,
            "notes": notes}


def _sampled_tau(policy: VerifiablePolicy, prop: Property, m: int, rng: np.random.Generator) -> np.ndarray:
    """tau (s) of m states drawn from the property's vertical box, as the decision rule sees
    it: uniform in its tau_s, or from a relative altitude and both rates drawn uniformly in
    theirs (inf: not closing, beyond the vertical horizon), or 0 (co-altitude)."""
    box = prop.box
    if "tau_s" in box:
        return rng.uniform(*box["tau_s"], size=m)
    if not prop.has_vertical_box:
        return np.zeros(m)
    from acas_dqn_ros.core.vertical import vertical_tau_s

    h, vz_own, vz_int = (rng.uniform(*box.get(k, (0.0, 0.0)), size=m) for k in ("h_m", "vz_own_mps", "vz_int_mps"))
    return vertical_tau_s(h, vz_own, vz_int, policy.advisor.model_config.vertical_threshold_m)


def sample_violations(policy: VerifiablePolicy, prop: Property, n: int, low, high, seed: int = 0) -> int:
    """How many of n states drawn uniformly from the property's box (and modes) violate it.
    For an altitude-aware policy the vertical inputs are drawn from the box too and read
    through the decision rule (a tau beyond the horizon gives COC), as the proof reads them."""
    rng = np.random.default_rng(seed)
    vertical = policy.input_dim > STATE_DIM
    boxes = prop.raw_boxes(low, high, (0.0, 0.0) if vertical else None)
    modes = prop.mode_codes(policy.kind)
    vol = np.array([np.prod(np.maximum(hi - lo, 1e-12)) for lo, hi in boxes])
    counts = rng.multinomial(n, vol / vol.sum())
    bad = 0
    for (lo, hi), k in zip(boxes, counts):
        for chunk in range(0, int(k), 250_000):
            m = min(250_000, int(k) - chunk)
            states = rng.uniform(lo, hi, size=(m, len(lo)))
            if vertical:
                states[:, STATE_DIM] = _sampled_tau(policy, prop, m, rng)
            mode_of_row = rng.choice(modes, size=m)
            for mode in modes:
                rows = mode_of_row == mode
                if rows.any():
                    codes, q = policy.decide(states[rows], mode)
                    bad += int(prop.violated(codes, q).sum())
    return bad


def symmetry_agreement(policy: VerifiablePolicy, n: int, low, high, seed: int = 0) -> dict:
    """Left/right mirror symmetry by dense sampling: the advisory for a state and mode against
    the mirrored advisory for the mirrored state (theta, psi negated) and mirrored mode."""
    rng = np.random.default_rng(seed)
    states = rng.uniform(low, high, size=(n, len(low)))
    modes = rng.integers(0, NUM_MODES, size=n) if policy.kind == "coherent" else np.zeros(n, dtype=np.int64)
    mirrored = states.copy()
    mirrored[:, THETA] *= -1.0
    mirrored[:, PSI] *= -1.0
    codes = np.empty(n, dtype=np.int64)
    codes_m = np.empty(n, dtype=np.int64)
    for mode in np.unique(modes):
        rows = modes == mode
        codes[rows] = policy.decide(states[rows], int(mode))[0]
        codes_m[rows] = policy.decide(mirrored[rows], int(MIRROR_MODE[mode]) if policy.kind == "coherent" else 0)[0]
    agree = MIRROR_ACTION[codes] == codes_m
    alerting = (codes != COC) | (codes_m != COC)
    return {"samples": n, "agreement": float(agree.mean()),
            "agreement_when_alerting": float(agree[alerting].mean()) if alerting.any() else None,
            "alerting_fraction": float(alerting.mean())}


def plot_counterexamples(advisor, results: list[dict], path: Path) -> Path | None:
    """Each counterexample on the policy map of its speeds, relative heading and mode."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    from .plot import ADVISORY_COLORS, advisory_legend, policy_map

    found = [r for r in results if r["counterexample"]]
    if not found:
        return None
    n_cols = min(len(found), 4)
    n_rows = -(-len(found) // n_cols)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.6 * n_cols, 5.4 * n_rows), squeeze=False)
    for ax in axes.ravel()[len(found):]:
        ax.set_visible(False)
    extent = float(advisor.model_config.range_max_m)
    for ax, r in zip(axes.ravel(), found):
        cx = r["counterexample"]
        s = cx["state"]
        mode = MODE_NAMES.index(cx["mode"]) if cx["mode"] in MODE_NAMES else 0
        xs, codes = policy_map(advisor, s["psi_deg"], s["v_own_mps"], s["v_int_mps"], extent, n=241, mode=mode)
        ax.imshow(codes, origin="lower", extent=(xs[0], xs[-1], xs[0], xs[-1]), cmap=ListedColormap(ADVISORY_COLORS),
                  vmin=-0.5, vmax=NUM_ACTIONS - 0.5, interpolation="nearest")
        ax.plot(0, 0, marker=">", color="k", markersize=9)
        th = np.deg2rad(s["theta_deg"])
        ax.plot(s["range_m"] * np.cos(th), s["range_m"] * np.sin(th), marker="X", color="red", markersize=13,
                markeredgecolor="k")
        ax.set_title(f"{r['name']}: {r['claim']}\nadvises {cx['advisory']} (in force {cx['mode']}), "
                     f"psi {s['psi_deg']:.0f} deg, v {s['v_own_mps']:.1f}/{s['v_int_mps']:.1f} m/s", fontsize=8)
        ax.set_xlabel("x, along ownship heading (m)")
        ax.set_ylabel("y, left (m)")
        advisory_legend(ax, loc="lower left")
    fig.suptitle(f"{advisor.name}: counterexamples (red X) on the policy map of their speeds, heading and mode",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / (5.4 * n_rows)))  # room for the title
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def markdown_table(report: dict) -> str:
    lines = ["| property | claim | modes | verdict | time (s) | boxes / MILPs | sampled violations |",
             "|---|---|---|---|---:|---:|---:|"]
    for r in report["properties"]:
        sampled = r.get("sampled_violations")
        n = report.get("samples_per_property")
        verdict = r["verdict"]
        if r["counterexample"]:
            s = r["counterexample"]["state"]
            verdict += (f": R {s['range_m']:.0f} m, theta {s['theta_deg']:.1f}, psi {s['psi_deg']:.1f} deg, "
                        f"v {s['v_own_mps']:.1f}/{s['v_int_mps']:.1f} -> {r['counterexample']['advisory']} "
                        f"({r['counterexample']['mode']})")
        modes = "all" if len(r["modes"]) == NUM_MODES else ", ".join(r["modes"])
        lines.append(f"| {r['name']} | {r['claim']} | {modes} | {verdict} | {r['time_s']:.1f} | "
                     f"{r['boxes']} / {r['milps']} | " + (f"{sampled} / {n:,}" if sampled is not None else "-") + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-verify", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("policy", type=Path, help="network weights file (.pt) of acas-train or acas-distill, or a "
                        "score table (.npz) of acas-solve-table (proven cell by cell: its values are multilinear)")
    parser.add_argument("--properties", type=Path, nargs="+", default=None,
                        help="property YAML files (default: config/properties/*.yaml except quick.yaml)")
    parser.add_argument("--only", nargs="+", default=None, help="check only these property names")
    parser.add_argument("--time-limit-s", type=float, default=120.0, help="wall-clock limit per property")
    parser.add_argument("--milp-time-limit-s", type=float, default=3.0, help="limit of one MILP before splitting")
    parser.add_argument("--milp-max-unstable", type=int, default=20,
                        help="solve a box exactly once it has at most this many unstable ReLUs")
    parser.add_argument("--table-depth", type=int, default=12,
                        help="score tables: halvings of a piece of one grid cell before it is left unknown")
    parser.add_argument("--samples", type=int, default=0,
                        help="also count violations among this many uniform samples per property (e.g. 1000000)")
    parser.add_argument("--symmetry-samples", type=int, default=0, help="check left/right symmetry on this many states")
    parser.add_argument("--coc-margin", type=float, default=None, help="decision rule margin (default: the node's)")
    parser.add_argument("--reversal-margin", type=float, default=None,
                        help="decision rule's online reversal cost (default: the node's)")
    parser.add_argument("--json", type=Path, default=None, help="write the report here")
    parser.add_argument("--markdown", type=Path, default=None, help="write the results table here")
    parser.add_argument("--plot", type=Path, default=None, help="draw the counterexamples on policy maps (PNG)")
    parser.add_argument("--vnnlib", type=Path, default=None,
                        help="write the properties as VNN-LIB into this folder, with the .verify.onnx they refer to")
    parser.add_argument("--expect-proven", action="store_true", help="exit 2 unless every property is proven")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    import torch
    torch.set_num_threads(1)  # many small batches: threads only add overhead
    try:
        advisor = load_advisor(args.policy, args.coc_margin, args.reversal_margin)
        from acas_dqn_ros.core.table import ScoreTablePolicy
        policy = VerifiableTable(advisor) if isinstance(advisor.policy, ScoreTablePolicy) else VerifiablePolicy(advisor)
        props = load_properties(args.properties or default_property_files())
        if args.only:
            missing = sorted(set(args.only) - {p.name for p in props})
            if missing:
                raise ValueError(f"no property named {', '.join(missing)}")
            props = [p for p in props if p.name in args.only]
        model = EncounterModel(advisor.model_config)
        flat = [p.name for p in props if policy.input_dim == STATE_DIM and p.has_vertical_box]
        if flat:
            print(f"acas-verify: note: {advisor.name} has no altitude input; skipping the properties with a vertical "
                  f"box: {', '.join(flat)}", file=sys.stderr)
            props = [p for p in props if p.name not in flat]
        low, high = policy_bounds(policy)
        for p in props:
            tau = p.tau_interval(model.config.vertical_threshold_m) if policy.input_dim > STATE_DIM else None
            if tau is not None and tau[0] <= model.config.tau_max_s:
                tau = (tau[0], min(tau[1], model.config.tau_max_s))
                p.raw_boxes(low, high, tau)  # a box outside the model fails here, before any work
            elif tau is None:
                p.raw_boxes(low, high)
    except (OSError, ValueError, KeyError) as exc:
        print(f"acas-verify: error: {exc}", file=sys.stderr)
        return 1
    options = VerifyOptions(time_limit_s=args.time_limit_s, milp_time_limit_s=args.milp_time_limit_s,
                            milp_max_unstable=args.milp_max_unstable, seed=args.seed, table_depth=args.table_depth)
    if isinstance(policy, VerifiableTable):
        arch, relus = "table " + "x".join(str(n) for n in policy.table.grid.shape), 0
        what = f"score table, grid {arch[6:]}"
    else:
        arch = "x".join(str(w.shape[0]) for w in policy.network.weights[:-1])
        relus = policy.network.n_relus
        what = f"hidden {arch}, {relus} ReLUs"
    print(f"acas-verify: {advisor.name} ({policy.kind}, {what}, COC margin "
          f"{advisor.coc_margin:g}, reversal margin {advisor.reversal_margin:g}): {len(props)} properties, "
          f"{args.time_limit_s:g} s limit each", flush=True)
    results = []
    bar = tqdm(props, unit="property", dynamic_ncols=True, file=sys.stderr)
    for prop in bar:
        bar.set_postfix_str(prop.name)
        r = verify_property(policy, prop, options, low, high)
        if args.samples:
            r["sampled_violations"] = sample_violations(policy, prop, args.samples, low, high, args.seed)
        results.append(r)
        extra = ""
        if r["counterexample"]:
            cx = r["counterexample"]
            extra = (f"\n    counterexample {json.dumps(cx['state'])} mode {cx['mode']}: advises {cx['advisory']}; "
                     f"Q {json.dumps(cx['q_values'])} ({cx['found_by']})")
        sampled = f", sampling: {r['sampled_violations']} of {args.samples:,} violate" if args.samples else ""
        if r["verdict"] == "unknown":
            sampled += f", {r['proven_volume_fraction']:.1%} of the box volume proven"
        tqdm.write(f"  {prop.name:<28} {r['verdict']:<15} {r['time_s']:7.1f} s  {r['boxes']:6d} boxes "
                   f"{r['milps']:5d} MILPs  {r['claim']}{sampled}{extra}", file=sys.stdout)
    bar.close()
    report = {"policy": str(args.policy), "name": advisor.name, "kind": policy.kind, "hidden_sizes": arch,
              "relus": relus, "coc_margin": advisor.coc_margin,
              "reversal_margin": advisor.reversal_margin, "time_limit_s": args.time_limit_s,
              "samples_per_property": args.samples or None, "properties": results}
    if args.symmetry_samples:
        report["symmetry"] = symmetry_agreement(policy, args.symmetry_samples, low, high, args.seed)
        s = report["symmetry"]
        print(f"  left/right symmetry over {s['samples']:,} sampled states: {s['agreement']:.4f} agree "
              f"({s['agreement_when_alerting']:.4f} where either alerts)")
    counts = {v: sum(r["verdict"] == v for r in results) for v in ("proven", "counterexample", "unknown")}
    print(f"acas-verify: {counts['proven']} proven, {counts['counterexample']} counterexample(s), "
          f"{counts['unknown']} unknown")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown_table(report))
    if args.plot:
        path = plot_counterexamples(advisor, results, args.plot)
        print(f"acas-verify: counterexamples drawn in {path}" if path else "acas-verify: no counterexample to draw")
    if args.vnnlib and isinstance(policy, VerifiableTable):
        print("acas-verify: error: --vnnlib exports network properties; a score table has no ONNX", file=sys.stderr)
        return 1
    if args.vnnlib:
        from .vnnlib import export_properties
        try:
            written = export_properties(props, policy, args.vnnlib, low, high, stem=args.policy.stem)
        except ValueError as exc:
            print(f"acas-verify: error: {exc}", file=sys.stderr)
            return 1
        onnx_names = " and ".join(w.name for w in written if w.suffix == ".onnx")
        print(f"acas-verify: {sum(w.suffix == '.vnnlib' for w in written)} VNN-LIB files and {onnx_names} in "
              f"{args.vnnlib}")
    if args.expect_proven and counts["proven"] != len(results):
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
