"""Exports of a Q-network: ONNX (normalization inside the graph) and NNet (the text format
of the ACAS Xu verification tools), plus a reader for NNet so exports can be checked."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .actions import ACTION_NAMES, COC, NUM_ACTIONS, PSI, RANGE, STATE_DIM, STATE_NAMES, STATE_UNITS, THETA
from .network import denormalize_states, normalize_states, relu_mlp_forward
from .advisor import MODE_LOOKUP, OutputSpace, online_costs, output_space
from .network import (CLOSEST_APPROACH_INPUTS, CLOSEST_APPROACH_SCALES, RELATIVE_SPEED_FLOOR_SQ, QNetwork,
                      closest_approach_bounds_si, closest_approach_inputs)
from .vertical import TAU_INPUT_NAME, VERTICAL_INPUT_NAMES


def layer_arrays(network: QNetwork) -> list[tuple[np.ndarray, np.ndarray]]:
    """(weight, bias) of each layer of the plain ReLU MLP the network computes on normalized
    inputs, float64, input first (a periodic encoding folded in front; a network of two kinds
    mixed at its prior: QNetwork.relu_mlp_layers)."""
    return network.relu_mlp_layers()


def tau_nodes(threshold_m: float, tau_max_s: float) -> tuple[list, list]:
    """ONNX nodes of core.vertical.vertical_tau_s on `state` [N, 8] (columns 5-7: h_m, vz_own_mps,
    vz_int_mps): `net_input` [N, 6] (the five horizontal states and tau clipped to [0, tau_max_s])
    and `vertical_threat` [N] bool (tau <= tau_max_s). A NaN altitude counts as co-altitude."""
    from onnx import helper, numpy_helper

    def const(name, value, dtype=np.float32):
        return numpy_helper.from_array(np.asarray(value, dtype=dtype), name)

    inits = [const("cols_h", [5], np.int64), const("cols_vo", [6], np.int64), const("cols_vi", [7], np.int64),
             const("cols_horizontal", [0, 1, 2, 3, 4], np.int64), const("v_threshold", threshold_m),
             const("tau_zero", 0.0), const("tau_max", tau_max_s), const("tau_never", 1.0e9),
             const("minus_one", -1.0)]
    nodes = [helper.make_node("Gather", ["state", "cols_h"], ["h"], axis=1),
             helper.make_node("Gather", ["state", "cols_vo"], ["vz_own"], axis=1),
             helper.make_node("Gather", ["state", "cols_vi"], ["vz_int"], axis=1),
             helper.make_node("Gather", ["state", "cols_horizontal"], ["horizontal"], axis=1),
             helper.make_node("Sub", ["vz_int", "vz_own"], ["h_rate"]),
             helper.make_node("Sign", ["h"], ["h_sign"]),
             helper.make_node("Mul", ["h_sign", "h_rate"], ["opening"]),
             helper.make_node("Mul", ["opening", "minus_one"], ["closing"]),
             helper.make_node("Abs", ["h"], ["h_abs"]),
             helper.make_node("Sub", ["h_abs", "v_threshold"], ["gap"]),
             helper.make_node("Greater", ["closing", "tau_zero"], ["converging"]),
             helper.make_node("Div", ["gap", "closing"], ["tau_converging"]),
             helper.make_node("Where", ["converging", "tau_converging", "tau_never"], ["tau_outside"]),
             helper.make_node("LessOrEqual", ["gap", "tau_zero"], ["close_now"]),
             helper.make_node("IsNaN", ["h"], ["h_unknown"]),
             helper.make_node("Or", ["close_now", "h_unknown"], ["co_altitude"]),
             helper.make_node("Where", ["co_altitude", "tau_zero", "tau_outside"], ["tau_raw"]),
             helper.make_node("LessOrEqual", ["tau_raw", "tau_max"], ["threat_col"]),
             helper.make_node("Squeeze", ["threat_col", "one_axis"], ["vertical_threat"]),
             helper.make_node("Clip", ["tau_raw", "tau_zero", "tau_max"], ["tau"]),
             helper.make_node("Concat", ["horizontal", "tau"], ["net_input"], axis=1)]
    return nodes, inits


def closest_approach_nodes(input_name: str, output: str = "closest_approach") -> tuple[list, list]:
    """ONNX nodes of core.network.closest_approach_inputs on the raw states `input_name` [N, >=5]:
    `output` [N, 3], the clipped and scaled time to CPA, miss and closing speed."""
    from onnx import helper, numpy_helper

    def const(name, value, dtype=np.float32):
        return numpy_helper.from_array(np.asarray(value, dtype=dtype), name)

    inits = [const(f"ca_col_{name}", [i], np.int64) for i, name in enumerate(("r", "theta", "psi", "v_own", "v_int"))]
    inits.append(const("ca_speed_floor", RELATIVE_SPEED_FLOOR_SQ))
    nodes = [helper.make_node("Gather", [input_name, f"ca_col_{name}"], [f"ca_{name}"], axis=1)
             for name in ("r", "theta", "psi", "v_own", "v_int")]

    def op(kind, inputs, out):
        nodes.append(helper.make_node(kind, inputs, [out]))

    op("Sub", ["ca_psi", "ca_theta"], "ca_dpsi")
    for angle in ("dpsi", "theta", "psi"):
        op("Cos", [f"ca_{angle}"], f"ca_cos_{angle}")
        op("Sin", [f"ca_{angle}"], f"ca_sin_{angle}")
    op("Mul", ["ca_v_int", "ca_cos_dpsi"], "ca_a1")
    op("Mul", ["ca_v_own", "ca_cos_theta"], "ca_a2")
    op("Sub", ["ca_a1", "ca_a2"], "ca_along")
    op("Mul", ["ca_v_int", "ca_sin_dpsi"], "ca_c1")
    op("Mul", ["ca_v_own", "ca_sin_theta"], "ca_c2")
    op("Add", ["ca_c1", "ca_c2"], "ca_across")
    op("Mul", ["ca_v_int", "ca_cos_psi"], "ca_vx1")
    op("Sub", ["ca_vx1", "ca_v_own"], "ca_vx")
    op("Mul", ["ca_v_int", "ca_sin_psi"], "ca_vy")
    op("Mul", ["ca_vx", "ca_vx"], "ca_vx2")
    op("Mul", ["ca_vy", "ca_vy"], "ca_vy2")
    op("Add", ["ca_vx2", "ca_vy2"], "ca_v2")
    op("Add", ["ca_v2", "ca_speed_floor"], "ca_speed_sq")
    op("Mul", ["ca_r", "ca_along"], "ca_r_along")
    op("Neg", ["ca_r_along"], "ca_r_closing")
    op("Relu", ["ca_r_closing"], "ca_r_closing_pos")
    op("Div", ["ca_r_closing_pos", "ca_speed_sq"], "ca_raw_0")
    op("Mul", ["ca_r", "ca_across"], "ca_r_across")
    op("Sqrt", ["ca_speed_sq"], "ca_speed")
    op("Div", ["ca_r_across", "ca_speed"], "ca_raw_1")
    op("Neg", ["ca_along"], "ca_raw_2")
    columns = []
    for k, spec in enumerate(CLOSEST_APPROACH_INPUTS):
        value = f"ca_raw_{k}"
        if spec["clip"] is not None:
            inits += [const(f"ca_lo_{k}", spec["clip"][0]), const(f"ca_hi_{k}", spec["clip"][1])]
            op("Clip", [value, f"ca_lo_{k}", f"ca_hi_{k}"], f"ca_clipped_{k}")
            value = f"ca_clipped_{k}"
        inits.append(const(f"ca_scale_{k}", spec["scale"]))
        op("Div", [value, f"ca_scale_{k}"], f"ca_input_{k}")
        columns.append(f"ca_input_{k}")
    nodes.append(helper.make_node("Concat", columns, [output], axis=1))
    return nodes, inits


def mirror_fold_nodes(input_name: str, n_inputs: int, output: str = "folded_input") -> tuple[list, list]:
    """ONNX nodes of the miss fold on the raw states `input_name` [N, n_inputs]: `output`, the
    states whose straight-line miss is negative mirrored (bearing and relative heading negated),
    and `fold_mirrored` [N, 1] bool, which rows were: those where range x (v_int sin(psi - theta)
    + v_own sin(theta)), the miss's sign, is negative (core.network.mirror_fold_rows; decided in
    float32)."""
    from onnx import helper, numpy_helper

    names = ("r", "theta", "psi", "v_own", "v_int")
    inits = [numpy_helper.from_array(np.array([i], dtype=np.int64), f"fold_col_{n}") for i, n in enumerate(names)]
    sign = np.ones(n_inputs, dtype=np.float32)
    sign[[THETA, PSI]] = -1.0
    inits += [numpy_helper.from_array(sign, "fold_sign"), numpy_helper.from_array(np.float32(0.0), "fold_zero")]
    nodes = [helper.make_node("Gather", [input_name, f"fold_col_{n}"], [f"fold_{n}"], axis=1) for n in names]
    for kind, inputs, out in (("Sub", ["fold_psi", "fold_theta"], "fold_dpsi"),
                              ("Sin", ["fold_dpsi"], "fold_sin_dpsi"),
                              ("Sin", ["fold_theta"], "fold_sin_theta"),
                              ("Mul", ["fold_v_int", "fold_sin_dpsi"], "fold_c1"),
                              ("Mul", ["fold_v_own", "fold_sin_theta"], "fold_c2"),
                              ("Add", ["fold_c1", "fold_c2"], "fold_across"),
                              ("Mul", ["fold_r", "fold_across"], "fold_r_across"),
                              ("Less", ["fold_r_across", "fold_zero"], "fold_mirrored"),
                              ("Mul", [input_name, "fold_sign"], "fold_mirror_image"),
                              ("Where", ["fold_mirrored", "fold_mirror_image", input_name], output)):
        nodes.append(helper.make_node(kind, inputs, [out]))
    return nodes, inits


def unfold_nodes(side_output: str, permutation: np.ndarray, output: str) -> tuple[list, list]:
    """ONNX nodes that put a folded network's outputs `side_output` [N, K] back on each state's
    own side: the mirrored rows' (fold_mirrored) outputs permuted by their mirror."""
    from onnx import helper, numpy_helper

    inits = [numpy_helper.from_array(np.asarray(permutation, dtype=np.int64), "fold_output_mirror")]
    nodes = [helper.make_node("Gather", [side_output, "fold_output_mirror"], ["fold_side_mirrored"], axis=1),
             helper.make_node("Where", ["fold_mirrored", "fold_side_mirrored", side_output], [output])]
    return nodes, inits


def relu_mlp_nodes(layers, state_mean, state_range, output: str, input_name: str = "state",
                   extra_inputs: str | None = None) -> tuple[list, list]:
    """ONNX nodes and initializers of `input_name` -> (x - mean) / range (then the columns of
    `extra_inputs` beside it) -> Gemm/Relu layers -> `output`: the network's arithmetic node by
    node (no tracing exporter)."""
    from onnx import helper, numpy_helper

    inits = [numpy_helper.from_array(np.asarray(state_mean, dtype=np.float32), "state_mean"),
             numpy_helper.from_array(np.asarray(state_range, dtype=np.float32), "state_range")]
    nodes = [helper.make_node("Sub", [input_name, "state_mean"], ["centered"]),
             helper.make_node("Div", ["centered", "state_range"], ["normalized" if extra_inputs else "h0"])]
    if extra_inputs:
        nodes.append(helper.make_node("Concat", ["normalized", extra_inputs], ["h0"], axis=1))
    current = "h0"
    for i, (w, b) in enumerate(layers):
        inits.append(numpy_helper.from_array(np.asarray(w, dtype=np.float32), f"W{i}"))
        inits.append(numpy_helper.from_array(np.asarray(b, dtype=np.float32), f"b{i}"))
        last = i == len(layers) - 1
        out = output if last else f"z{i + 1}"
        nodes.append(helper.make_node("Gemm", [current, f"W{i}", f"b{i}"], [out], transB=1))
        if not last:
            nodes.append(helper.make_node("Relu", [out], [f"h{i + 1}"]))
            current = f"h{i + 1}"
    return nodes, inits


def save_onnx(nodes, inits, inputs, outputs, graph_name: str, metadata: dict, path: str | os.PathLike,
              producer: str = "acas-dqn") -> Path:
    """Check and write an opset-17 model; metadata values that are not strings go in as JSON."""
    import onnx
    from onnx import helper

    graph = helper.make_graph(nodes, graph_name, inputs, outputs, initializer=inits)
    model = helper.make_model(graph, producer_name=producer, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    for key, value in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value if isinstance(value, str) else json.dumps(value)
    onnx.checker.check_model(model)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return path


def export_onnx(network: QNetwork, path: str | os.PathLike, metadata: dict | None = None,
                space: OutputSpace | None = None, coc_margin: float = 0.0, range_max_m: float = 3000.0,
                vertical: tuple[float, float] | None = None, reversal_margin: float = 0.0) -> Path:
    """Write an ONNX model of a policy and its decision rule (core.advisor.Advisor).

    Memoryless (the paper's contract): input `state` float32 [N, 5] raw SI units; outputs
    `q_values` float32 [N, 6] (the network's Q-values, highest best) and `advisory` int64 [N].
    Coherent: inputs `state`, `prev_advisory` int64 [N] (0-5) and `last_sense` int64 [N] (+1
    left, -1 right, 0 none); outputs `q_values` [N, 6] with the coherence costs and the online
    costs (COC margin, reversal margin) included, and `advisory` [N]. A network of the
    intruder's two kinds takes `straight_belief` float32 [N] too, the belief that mixes them. In
    all, `advisory` is
    what the advisory node issues for those inputs with these online costs: argmax, and COC
    beyond range_max_m or for a non-finite range. The graph is built node by node (no tracing
    exporter), exactly the arithmetic of the network and the advisor.

    Altitude-aware (vertical = (vertical_threshold_m, tau_max_s)): `state` is [N, 8], the five
    horizontal states then h_m (intruder minus ownship altitude, m, up), vz_own_mps and
    vz_int_mps (m/s, up positive); the graph computes tau as core.vertical does, and
    `advisory` is COC too for an intruder beyond the vertical horizon. A NaN h_m (altitude
    unknown) is co-altitude.
    """
    from onnx import TensorProto, helper, numpy_helper

    space = space or output_space("memoryless")
    if space.n_outputs != network.n_policy_outputs:
        raise ValueError(f"a {space.kind} export needs {space.n_outputs} network outputs, not "
                         f"{network.n_policy_outputs}")
    if (vertical is not None) != (network.input_dim > STATE_DIM):
        raise ValueError(f"a network of {network.input_dim} inputs needs vertical={'(threshold, tau_max)' if network.input_dim > STATE_DIM else 'None'}")
    pre_nodes, pre_inits = tau_nodes(*vertical) if vertical is not None else ([], [])
    values_name = "q_values" if space.kind == "memoryless" else "g_values"
    kinds = network.n_kinds == 2
    net_input = "net_input" if vertical is not None else "state"
    mlp_output = "kind_values" if kinds else values_name
    if network.mirror_fold is not None:  # the MLP answers the folded states, its outputs unfolded after it
        fold_nodes, fold_inits = mirror_fold_nodes(net_input, network.input_dim)
        pre_nodes, pre_inits = pre_nodes + fold_nodes, pre_inits + fold_inits
        net_input, mlp_output = "folded_input", "side_" + mlp_output
    if network.closest_approach:
        ca_nodes, ca_inits = closest_approach_nodes(net_input)
        pre_nodes, pre_inits = pre_nodes + ca_nodes, pre_inits + ca_inits
    nodes, inits = relu_mlp_nodes(network.relu_mlp_layers(keep_kinds=True) if kinds else layer_arrays(network),
                                  network.state_mean.cpu().numpy(), network.state_range.cpu().numpy(),
                                  mlp_output, net_input, "closest_approach" if network.closest_approach else None)
    nodes, inits = pre_nodes + nodes, pre_inits + inits
    if network.mirror_fold is not None:
        permutation = network.output_permutation() if kinds else np.asarray(network.output_mirror)
        post_nodes, post_inits = unfold_nodes(mlp_output, permutation, mlp_output[len("side_"):])
        nodes, inits = nodes + post_nodes, inits + post_inits
    if kinds:  # values = turning + straight_belief * (straight - turning), per row
        k = network.n_policy_outputs
        inits += [numpy_helper.from_array(np.array([v], dtype=np.int64), name)
                  for v, name in ((0, "kind_start"), (k, "kind_middle"), (2 * k, "kind_end"))]
        nodes += [helper.make_node("Slice", ["kind_values", "kind_start", "kind_middle", "one_axis"], ["v_straight"]),
                  helper.make_node("Slice", ["kind_values", "kind_middle", "kind_end", "one_axis"], ["v_turning"]),
                  helper.make_node("Sub", ["v_straight", "v_turning"], ["kind_difference"]),
                  helper.make_node("Unsqueeze", ["straight_belief", "one_axis"], ["belief_column"]),
                  helper.make_node("Mul", ["kind_difference", "belief_column"], ["kind_shift"]),
                  helper.make_node("Add", ["v_turning", "kind_shift"], [values_name])]
    if reversal_margin and space.kind != "coherent":
        raise ValueError("a reversal margin needs a coherent policy (the mode is its input)")
    margin = np.zeros(NUM_ACTIONS, dtype=np.float32)
    margin[COC] = coc_margin
    n_state = STATE_DIM + (len(VERTICAL_INPUT_NAMES) if vertical is not None else 0)
    inputs = [helper.make_tensor_value_info("state", TensorProto.FLOAT, ["N", n_state])]
    if kinds:
        inputs.append(helper.make_tensor_value_info("straight_belief", TensorProto.FLOAT, ["N"]))
    if space.kind == "memoryless":
        inits.append(numpy_helper.from_array(margin, "coc_margin"))
        nodes.append(helper.make_node("Add", ["q_values", "coc_margin"], ["decision_q"]))
    else:
        inputs += [helper.make_tensor_value_info("prev_advisory", TensorProto.INT64, ["N"]),
                   helper.make_tensor_value_info("last_sense", TensorProto.INT64, ["N"])]
        inits += [numpy_helper.from_array(np.array(3, dtype=np.int64), "three"),
                  numpy_helper.from_array(np.array(1, dtype=np.int64), "one"),
                  numpy_helper.from_array(MODE_LOOKUP.reshape(-1).astype(np.int64), "mode_lookup"),
                  numpy_helper.from_array(space.column.astype(np.int64), "mode_columns"),
                  numpy_helper.from_array((space.rewards + online_costs(coc_margin, reversal_margin)).astype(np.float32),
                                          "mode_rewards")]
        nodes += [helper.make_node("Mul", ["prev_advisory", "three"], ["prev3"]),
                  helper.make_node("Add", ["last_sense", "one"], ["sense1"]),
                  helper.make_node("Add", ["prev3", "sense1"], ["mode_key"]),
                  helper.make_node("Gather", ["mode_lookup", "mode_key"], ["mode"], axis=0),
                  helper.make_node("Gather", ["mode_columns", "mode"], ["columns"], axis=0),
                  helper.make_node("Gather", ["mode_rewards", "mode"], ["rewards"], axis=0),
                  helper.make_node("GatherElements", ["g_values", "columns"], ["g_taken"], axis=1),
                  helper.make_node("Add", ["g_taken", "rewards"], ["q_values"]),
                  helper.make_node("Identity", ["q_values"], ["decision_q"])]
    inits += [numpy_helper.from_array(np.array([RANGE], dtype=np.int64), "range_index"),
              numpy_helper.from_array(np.array([range_max_m], dtype=np.float32), "range_max"),
              numpy_helper.from_array(np.array(COC, dtype=np.int64), "coc_code")]
    nodes += [helper.make_node("ArgMax", ["decision_q"], ["greedy"], axis=1, keepdims=0),
              helper.make_node("Gather", ["state", "range_index"], ["range_col"], axis=1),
              helper.make_node("Squeeze", ["range_col", "one_axis"], ["range_m"]),
              helper.make_node("LessOrEqual", ["range_m", "range_max"], ["horizontal_threat"])]
    if vertical is not None:
        nodes.append(helper.make_node("And", ["horizontal_threat", "vertical_threat"], ["in_range"]))
    else:
        nodes.append(helper.make_node("Identity", ["horizontal_threat"], ["in_range"]))
    nodes.append(helper.make_node("Where", ["in_range", "greedy", "coc_code"], ["advisory"]))
    inits.append(numpy_helper.from_array(np.array([1], dtype=np.int64), "one_axis"))
    state_names = list(STATE_NAMES) + (list(VERTICAL_INPUT_NAMES) if vertical is not None else [])
    state_units = list(STATE_UNITS) + (["m", "m/s", "m/s"] if vertical is not None else [])
    meta = {
        "action_order": json.dumps(list(ACTION_NAMES)),
        "state_order": json.dumps(state_names),
        "state_units": json.dumps(state_units),
        "policy_kind": space.kind,
        "output": ("Q-value per action in action_order, highest is best; advisory: the decision with "
                   f"coc_margin {coc_margin}, reversal_margin {reversal_margin} and COC beyond {range_max_m} m"),
        "sign_convention": "positive bank is a left turn; theta counter-clockwise from the ownship heading",
        "coc_margin": json.dumps(coc_margin),
        "reversal_margin": json.dumps(reversal_margin),
        "outputs": json.dumps(space.metadata()),
    }
    if vertical is not None:
        meta["vertical"] = json.dumps({"vertical_threshold_m": vertical[0], "tau_max_s": vertical[1],
                                       "tau": "time until |h_m| < vertical_threshold_m at the present rates; "
                                              "beyond tau_max_s the intruder is no threat (advisory COC)"})
    if space.kind == "coherent":
        meta["inputs"] = (f"state [N,{n_state}] raw SI ({', '.join(state_names)}); prev_advisory [N] int64 "
                          "advisory code in force (0-5); last_sense [N] int64 +1 left, -1 right, 0 none")
    if kinds:
        meta["inputs"] = meta.get("inputs", f"state [N,{n_state}]") + (
            "; straight_belief [N] float32: the belief that the intruder flies straight (core.kind_belief; "
            f"the prior {network.kind_prior:g} for a track first seen), which mixes the two kinds' values")
        meta["kinds"] = json.dumps({"names": ["straight", "turning"], "prior_straight": network.kind_prior})
    if network.closest_approach:
        meta["closest_approach_inputs"] = json.dumps(list(CLOSEST_APPROACH_INPUTS))
    if network.mirror_fold is not None:
        meta["mirror_fold"] = json.dumps({
            "by": network.mirror_fold, "output_mirror": list(network.output_mirror),
            "rule": "a state whose straight-line miss is negative is mirrored (theta, psi negated) before the "
                    "network and its outputs mirrored after it (inside this graph)"})
    meta.update(metadata or {})
    outputs = [helper.make_tensor_value_info("q_values", TensorProto.FLOAT, ["N", NUM_ACTIONS]),
               helper.make_tensor_value_info("advisory", TensorProto.INT64, ["N"])]
    return save_onnx(nodes, inits, inputs, outputs, f"acas_dqn_{space.kind}", meta, path)


def export_nnet(network: QNetwork, path: str | os.PathLike, input_min, input_max,
                comment: str = "", space: OutputSpace | None = None, mode: int | None = None) -> Path:
    """Write the NNet text format (Julian's ACAS Xu format): header, sizes, input bounds,
    means and ranges (inputs then output), then each layer's weights row by row and biases.

    A coherent network is written for one mode: its last layer is composed with that mode's
    selection of outputs and its coherence rewards, so the file's six outputs are Q(s, mode, a)
    (one file per mode, as the ACAS Xu networks are one per previous advisory).

    A network that reads the closest-approach inputs is written as the ReLU MLP it is over the
    states and those three, which follow the states as inputs in SI units (s, m, m/s), with
    their bounds over [input_min, input_max] as their input bounds: the file holds the network
    exactly, and a verifier reading it treats the three as free within their bounds."""
    path = Path(path)
    layers = layer_arrays(network)
    if space is not None and space.kind == "coherent":
        if mode is None:
            raise ValueError("a coherent network is exported one mode per NNet file: give mode")
        w, b = layers[-1]
        select, offset = space.q_map(mode)
        layers[-1] = (select @ w, select @ b + offset)
    n_state = network.input_dim
    input_names = list(STATE_NAMES) + [TAU_INPUT_NAME] * (n_state - STATE_DIM)
    input_units = list(STATE_UNITS) + ["s"] * (n_state - STATE_DIM)
    input_min, input_max = [float(v) for v in input_min], [float(v) for v in input_max]
    mean = [float(v) for v in network.state_mean]
    rng = [float(v) for v in network.state_range]
    if network.closest_approach:  # inputs in SI after the states; the file's normalization scales them
        f_lo, f_hi = closest_approach_bounds_si(input_min, input_max)
        input_names += [spec["name"] for spec in CLOSEST_APPROACH_INPUTS]
        input_units += ["s", "m", "m/s"]
        input_min += [float(v) for v in f_lo]
        input_max += [float(v) for v in f_hi]
        mean += [0.0] * len(CLOSEST_APPROACH_SCALES)
        rng += [float(v) for v in CLOSEST_APPROACH_SCALES]
    n_in = len(input_names)
    sizes = [n_in] + [w.shape[0] for w, _ in layers]
    mean, rng = mean + [0.0], rng + [1.0]

    def row(values) -> str:
        return ",".join(f"{float(v):.10g}" for v in values) + ",\n"

    lines = [f"// acas-dqn Q-network. Inputs: {', '.join(f'{n} ({u})' for n, u in zip(input_names, input_units))}.\n",
             f"// Outputs: Q-values in order {', '.join(ACTION_NAMES)}; highest is best.\n"]
    if network.closest_approach:
        lines.append(f"// Inputs {n_state + 1}-{n_in} are computed from the first five (acas_dqn_ros.core.network."
                     "closest_approach_inputs: the straight-line time to the closest approach, 0 when diverging, "
                     "clipped to 0-120 s; the signed miss, clipped to +-1500 m; the closing speed). Their bounds "
                     "below hold over the input box; a verifier that treats them as free inputs checks an "
                     "over-approximation (a proof holds, a counterexample must be checked on the real inputs).\n")
    if network.mirror_fold is not None:
        lines.append("// Folded by the sign of the straight-line miss (acas_dqn_ros.core.network.mirror_fold_rows): "
                     "this file holds the network of the states whose miss is >= 0. A state whose miss is negative "
                     "is answered as its mirror image's (theta, psi negated) with the outputs mirrored: Q(s, mode, a) "
                     "= Q(mirror s, mirror mode, mirror a), mirror swapping LEFT and RIGHT (the file of the mirror "
                     "mode). Over a box that holds both sides, this file alone covers the side of miss >= 0.\n")
    for text in comment.splitlines():
        lines.append(f"// {text}\n")
    lines.append(row([len(layers), n_in, NUM_ACTIONS, max(sizes)]))
    lines.append(row(sizes))
    lines.append("0,\n")
    lines.append(row(input_min))
    lines.append(row(input_max))
    lines.append(row(mean))
    lines.append(row(rng))
    for w, b in layers:
        lines.extend(row(r) for r in w)
        lines.extend(f"{float(v):.10g},\n" for v in b)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(lines))
    return path


class NNetModel:
    """A network read from an NNet file, evaluated in numpy as the NNet tools do
    (inputs clipped to their bounds, normalized, ReLU on hidden layers, output de-normalized)."""

    def __init__(self, path: str | os.PathLike):
        rows = []
        for line in Path(path).read_text().splitlines():
            if line.startswith("//") or not line.strip():
                continue
            rows.append([float(v) for v in line.strip().rstrip(",").split(",")])
        n_layers, n_in, n_out, _ = (int(v) for v in rows[0])
        sizes = [int(v) for v in rows[1]]
        self.input_min = np.array(rows[3])
        self.input_max = np.array(rows[4])
        self.mean = np.array(rows[5])
        self.range = np.array(rows[6])
        cursor = 7
        self.layers = []
        for i in range(n_layers):
            w = np.array(rows[cursor:cursor + sizes[i + 1]])
            cursor += sizes[i + 1]
            b = np.array([r[0] for r in rows[cursor:cursor + sizes[i + 1]]])
            cursor += sizes[i + 1]
            self.layers.append((w, b))
        n_derived = len(CLOSEST_APPROACH_INPUTS)
        if n_in not in (STATE_DIM, STATE_DIM + 1, STATE_DIM + n_derived, STATE_DIM + 1 + n_derived) \
                or n_out != NUM_ACTIONS:
            raise ValueError(f"{path}: {n_in} inputs and {n_out} outputs, expected {STATE_DIM} (or {STATE_DIM + 1} "
                             f"with tau_s; {n_derived} more with the closest-approach inputs) and {NUM_ACTIONS}")
        self.n_inputs = n_in
        self.closest_approach = n_in >= STATE_DIM + n_derived
        self.n_state_inputs = n_in - (n_derived if self.closest_approach else 0)

    def evaluate(self, states: np.ndarray) -> np.ndarray:
        """Q of raw states (N, n_state_inputs), or (N, n_inputs) with the closest-approach inputs
        given in SI after them; the file's own clipping and normalization."""
        x = np.asarray(states, dtype=np.float64)
        if self.closest_approach and x.shape[1] == self.n_state_inputs:
            x = np.concatenate([x, closest_approach_inputs(x) * CLOSEST_APPROACH_SCALES], axis=1)
        x = np.clip(x, self.input_min, self.input_max)
        h = normalize_states(x, self.mean[:-1], self.range[:-1])
        out = relu_mlp_forward([w for w, _ in self.layers], [b for _, b in self.layers], h)
        return denormalize_states(out, self.mean[-1], self.range[-1])
