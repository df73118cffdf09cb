"""VNN-LIB export of the properties, so external verifiers (alpha-beta-CROWN, Marabou,
nnenum, NNV) check the same claims on the same network.

Each policy gets one ONNX made for verification, `<policy>.verify.onnx`: input `state`
float32 [1, 5] in raw SI units (range m, angles rad, speeds m/s; normalization inside), one
output `q_all` float32 [1, 6 * modes]: Q(s, mode, advisory) for every mode in force, mode
major (Q index = 6 * mode + advisory), coherence rewards and COC margin included, so the
advisory is the argmax of the mode's six. Piecewise linear only (Gemm, Relu, Sub, Div), as
VNN-COMP tools require. A memoryless policy has one mode. A network that reads the
closest-approach inputs takes them as inputs after the states, in SI (`state` [1, 8] or [1, 9]),
each .vnnlib bounding them over its box: an unsat proves the property, a sat point is a
candidate to check on its states.

Each (property, mode, box piece) gets one `.vnnlib` file: the box on X_0..X_4 and the
violation on Y (VNN-LIB convention: `sat` means a counterexample exists).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, NUM_ACTIONS, STATE_DIM, STATE_NAMES
from acas_dqn_ros.core.advisor import MODE_NAMES, NUM_MODES
from acas_dqn_ros.core.export import relu_mlp_nodes, save_onnx
from acas_dqn_ros.core.network import CLOSEST_APPROACH_INPUTS, CLOSEST_APPROACH_SCALES, closest_approach_bounds_si

from .properties import Property, VerifiablePolicy, _action, mirror_box


def input_names(policy: VerifiablePolicy) -> list[str]:
    """The verification network's inputs: the five states, tau_s (s) for an altitude-aware
    policy, then the closest-approach inputs (SI) for a network that reads them."""
    return (list(STATE_NAMES) + ["tau_s"] * (policy.input_dim - STATE_DIM)
            + ([spec["name"] for spec in CLOSEST_APPROACH_INPUTS] if policy.closest_approach else []))


def input_box(policy: VerifiablePolicy, raw_lo: np.ndarray, raw_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box of the verification network's inputs over a raw box: itself, then the bounds of
    the closest-approach inputs over it (SI) for a network that reads them."""
    if not policy.closest_approach:
        return np.asarray(raw_lo, dtype=np.float64), np.asarray(raw_hi, dtype=np.float64)
    f_lo, f_hi = closest_approach_bounds_si(raw_lo, raw_hi)
    return np.concatenate([raw_lo, f_lo]), np.concatenate([raw_hi, f_hi])


def n_modes(policy: VerifiablePolicy) -> int:
    return NUM_MODES if policy.kind == "coherent" else 1


def write_verification_onnx(policy: VerifiablePolicy, path: Path, mirrored: bool = False) -> Path:
    """The verification ONNX; mirrored (a folded network): the one of the mirrored side, whose
    Q are those of the states whose mirror images are its inputs (outputs mirrored inside)."""
    from onnx import TensorProto, helper

    maps = [policy.q_map(m) for m in range(n_modes(policy))]
    if mirrored:
        maps = [(matrix @ policy.output_mirror_matrix(), offset) for matrix, offset in maps]
    full = policy.network.with_output_map(np.vstack([m for m, _ in maps]), np.concatenate([o for _, o in maps]))
    mean, scale = policy.state_mean, policy.state_range
    if policy.closest_approach:  # the three computed inputs follow the states, in SI
        mean = np.concatenate([mean, np.zeros(len(CLOSEST_APPROACH_INPUTS))])
        scale = np.concatenate([scale, CLOSEST_APPROACH_SCALES])
    nodes, inits = relu_mlp_nodes(list(zip(full.weights, full.biases)), mean, scale, "q_all")
    modes = [MODE_NAMES[m] for m in range(n_modes(policy))] if policy.kind == "coherent" else ["any"]
    names = input_names(policy)
    meta = {"state_order": names, "action_order": list(ACTION_NAMES), "mode_order": modes,
            "policy": policy.advisor.name,
            "output": "q_all[6 * mode + advisory]: Q with coherence rewards and COC margin; "
                      "argmax over a mode's six is the advisory"}
    if policy.mirror_fold is not None:
        meta["mirror_fold"] = (
            "the network is folded by the sign of the straight-line miss; this ONNX answers "
            + ("the mirror images (theta, psi negated) of the states whose miss is negative: its inputs are "
               "those images, its Q the real states'" if mirrored else "the states whose miss is >= 0")
            + ". Each property has a .vnnlib for each side; both unsat proves it, a sat point is a candidate "
              "to check on the real policy (the side's miss sign is not in the box)")
    return save_onnx(nodes, inits, [helper.make_tensor_value_info("state", TensorProto.FLOAT, [1, len(names)])],
                     [helper.make_tensor_value_info("q_all", TensorProto.FLOAT, [1, NUM_ACTIONS * len(modes)])],
                     "acas_dqn_verify", meta, path, producer="acas-dqn acas-verify")


def _num(v: float) -> str:
    return repr(float(v))


def vnnlib_text(prop: Property, policy: VerifiablePolicy, mode: int, raw_lo: np.ndarray, raw_hi: np.ndarray) -> str:
    """The property on one mode and one box piece (raw SI box), as VNN-LIB."""
    n_out = NUM_ACTIONS * n_modes(policy)
    base = NUM_ACTIONS * (mode if policy.kind == "coherent" else 0)
    lines = [f"; acas-dqn property {prop.name}: {prop.claim_text()}",
             f"; {prop.description}".rstrip() if prop.description else ";",
             f"; policy {policy.advisor.name}, mode in force "
             f"{MODE_NAMES[mode] if policy.kind == 'coherent' else 'any (memoryless)'}",
             "; X: state " + ", ".join(input_names(policy)) + " (SI, angles rad); Y: q_all of the .verify.onnx",
             "; the assertions describe a violation: sat = counterexample, unsat = the property holds"]
    x_lo, x_hi = input_box(policy, raw_lo, raw_hi)
    if policy.closest_approach:
        lines += [f"; X_{policy.input_dim}..X_{len(x_lo) - 1} are computed from the states (time to CPA, miss, "
                  "closing speed; acas_dqn_ros.core.network): their bounds here hold over this box, so unsat "
                  "proves the property and a sat point is a candidate to check on its states"]
    lines.append("")
    lines += [f"(declare-const X_{i} Real)" for i in range(len(x_lo))]
    lines += [f"(declare-const Y_{j} Real)" for j in range(n_out)]
    lines.append("")
    for i in range(len(x_lo)):
        lines += [f"(assert (>= X_{i} {_num(x_lo[i])}))", f"(assert (<= X_{i} {_num(x_hi[i])}))"]
    kind, arg = prop.claim_kind, prop.claim[prop.claim_kind]
    if kind in ("advisory_in", "advisory_not_in"):
        terms = []
        for a in prop.violating_advisories():
            parts = " ".join(f"(>= Y_{base + a} Y_{base + b})" for b in range(NUM_ACTIONS) if b != a)
            terms.append(f"(and {parts})")
        lines.append(f"(assert (or {' '.join(terms)}))")
    elif kind == "q_difference":
        if float(arg["at_least"]) != 0.0:
            raise ValueError(f"{prop.name}: VNN-LIB output constraints compare two outputs or an output and a "
                             f"constant; a q_difference needs at_least 0 to be exported")
        lines.append(f"(assert (<= Y_{base + _action(arg['a'])} Y_{base + _action(arg['b'])}))")
    elif kind == "q_not_lowest":
        a = _action(arg)
        parts = " ".join(f"(>= Y_{base + b} Y_{base + a})" for b in range(NUM_ACTIONS) if b != a)
        lines.append(f"(assert (and {parts}))")
    else:
        lines.append(f"(assert (<= Y_{base + _action(arg['a'])} {_num(arg['value'])}))")
    return "\n".join(lines) + "\n"


def export_properties(props: list[Property], policy: VerifiablePolicy, out_dir: Path, low, high,
                      stem: str | None = None) -> list[Path]:
    """<out_dir>/<stem>.verify.onnx (stem: the policy's name) and one .vnnlib per (property,
    mode, box piece), with instances.csv listing the (onnx, vnnlib) pairs."""
    out_dir = Path(out_dir)
    name = stem or policy.advisor.name
    written = [write_verification_onnx(policy, out_dir / f"{name}.verify.onnx")]
    sides = [("", written[0])]
    if policy.mirror_fold is not None:  # a folded network: the mirrored side's ONNX and files too
        mirrored_onnx = write_verification_onnx(policy, out_dir / f"{name}.verify.mirrored.onnx", mirrored=True)
        sides.append(("__mirrored", mirrored_onnx))
    index = []
    for prop in props:
        for mode in prop.mode_codes(policy.kind):
            for k, (lo, hi) in enumerate(prop.raw_boxes(low, high)):
                suffix = (f"__{MODE_NAMES[mode].replace('/', '_')}" if policy.kind == "coherent" else "") + \
                         (f"__box{k}" if len(prop.raw_boxes(low, high)) > 1 else "")
                for side, onnx_path in sides:
                    box = mirror_box(lo, hi) if side else (lo, hi)
                    path = out_dir / f"{prop.name}{suffix}{side}.vnnlib"
                    path.write_text(vnnlib_text(prop, policy, mode, *box))
                    written.append(path)
                    index.append(f"{onnx_path.name},{path.name}")
    written[1:1] = [p for _, p in sides[1:]]
    (out_dir / "instances.csv").write_text("\n".join(index) + "\n")  # VNN-COMP's onnx,vnnlib list
    return written + [out_dir / "instances.csv"]


_ASSERT_BOUND = re.compile(r"\(assert \((<=|>=) X_(\d+) ([-+0-9.eE]+|inf|-inf)\)\)")
_CMP = re.compile(r"\((<=|>=) Y_(\d+) (Y_(\d+)|[-+0-9.eE]+)\)")


def parse_vnnlib(text: str) -> tuple[np.ndarray, np.ndarray, list[list[tuple[str, int, object]]]]:
    """A file written by `vnnlib_text`: (X low, X high, violation as a list of cases, each a
    list of (op, output index, other output index or constant))."""
    n_x = len(re.findall(r"\(declare-const X_\d+ Real\)", text))
    lo, hi = np.full(n_x, -np.inf), np.full(n_x, np.inf)
    for op, i, v in _ASSERT_BOUND.findall(text):
        (lo if op == ">=" else hi)[int(i)] = float(v)
    out_asserts = [line for line in text.splitlines() if line.startswith("(assert") and "Y_" in line]
    cases = []
    for line in out_asserts:
        groups = re.findall(r"\(and ((?:\([^()]*\) ?)+)\)", line) or [line]
        for g in groups:
            cases.append([(op, int(i), ("Y", int(j)) if j else float(other)) for op, i, other, j in _CMP.findall(g)])
    return lo, hi, cases


def case_holds(case, y: np.ndarray) -> np.ndarray:
    """Which rows of outputs y (N, n) satisfy every comparison of a parsed case."""
    ok = np.ones(y.shape[0], dtype=bool)
    for op, i, other in case:
        rhs = y[:, other[1]] if isinstance(other, tuple) else other
        ok &= (y[:, i] >= rhs) if op == ">=" else (y[:, i] <= rhs)
    return ok
