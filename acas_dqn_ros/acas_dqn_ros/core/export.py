"""Exports of a Q-network: ONNX (normalization inside the graph) and NNet (the text format
of the ACAS Xu verification tools), plus a reader for NNet so exports can be checked."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .actions import ACTION_NAMES, NUM_ACTIONS, STATE_DIM, STATE_NAMES, STATE_UNITS
from .network import QNetwork


def _layers(network: QNetwork) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(m.weight.detach().cpu().double().numpy(), m.bias.detach().cpu().double().numpy())
            for m in network.linear_layers()]


def export_onnx(network: QNetwork, path: str | os.PathLike, metadata: dict | None = None) -> Path:
    """Write an ONNX model: input `state` float32 [N, 5] raw SI units, output `q_values`
    float32 [N, 6] in the paper's action order (highest best).

    The graph is built node by node (Sub, Div, then Gemm/Relu), so it does not depend on a
    tracing exporter and is exactly the network's arithmetic.
    """
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    path = Path(path)
    inits = [
        numpy_helper.from_array(network.state_mean.cpu().numpy().astype(np.float32), "state_mean"),
        numpy_helper.from_array(network.state_range.cpu().numpy().astype(np.float32), "state_range"),
    ]
    nodes = [helper.make_node("Sub", ["state", "state_mean"], ["centered"]),
             helper.make_node("Div", ["centered", "state_range"], ["h0"])]
    layers = _layers(network)
    current = "h0"
    for i, (w, b) in enumerate(layers):
        inits.append(numpy_helper.from_array(w.astype(np.float32), f"W{i}"))
        inits.append(numpy_helper.from_array(b.astype(np.float32), f"b{i}"))
        last = i == len(layers) - 1
        out = "q_values" if last else f"z{i + 1}"
        nodes.append(helper.make_node("Gemm", [current, f"W{i}", f"b{i}"], [out], transB=1))
        if not last:
            nodes.append(helper.make_node("Relu", [out], [f"h{i + 1}"]))
            current = f"h{i + 1}"
    graph = helper.make_graph(
        nodes, "acas_dqn",
        [helper.make_tensor_value_info("state", TensorProto.FLOAT, ["N", STATE_DIM])],
        [helper.make_tensor_value_info("q_values", TensorProto.FLOAT, ["N", NUM_ACTIONS])],
        initializer=inits)
    model = helper.make_model(graph, producer_name="acas-dqn", opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    meta = {
        "action_order": json.dumps(list(ACTION_NAMES)),
        "state_order": json.dumps(list(STATE_NAMES)),
        "state_units": json.dumps(list(STATE_UNITS)),
        "output": "Q-value per action in action_order, highest is best",
        "sign_convention": "positive bank is a left turn; theta counter-clockwise from the ownship heading",
    }
    for key, value in (metadata or {}).items():
        meta[key] = value if isinstance(value, str) else json.dumps(value)
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.checker.check_model(model)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return path


def export_nnet(network: QNetwork, path: str | os.PathLike, input_min, input_max,
                comment: str = "") -> Path:
    """Write the NNet text format (Julian's ACAS Xu format): header, sizes, input bounds,
    means and ranges (inputs then output), then each layer's weights row by row and biases."""
    path = Path(path)
    layers = _layers(network)
    sizes = [STATE_DIM] + [w.shape[0] for w, _ in layers]
    mean = [float(v) for v in network.state_mean] + [0.0]
    rng = [float(v) for v in network.state_range] + [1.0]

    def row(values) -> str:
        return ",".join(f"{float(v):.10g}" for v in values) + ",\n"

    lines = [f"// acas-dqn Q-network. Inputs: {', '.join(f'{n} ({u})' for n, u in zip(STATE_NAMES, STATE_UNITS))}.\n",
             f"// Outputs: Q-values in order {', '.join(ACTION_NAMES)}; highest is best.\n"]
    for text in comment.splitlines():
        lines.append(f"// {text}\n")
    lines.append(row([len(layers), STATE_DIM, NUM_ACTIONS, max(sizes)]))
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
        if (n_in, n_out) != (STATE_DIM, NUM_ACTIONS):
            raise ValueError(f"{path}: {n_in} inputs and {n_out} outputs, expected {STATE_DIM} and {NUM_ACTIONS}")

    def evaluate(self, states: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(states, dtype=np.float64), self.input_min, self.input_max)
        h = (x - self.mean[:-1]) / self.range[:-1]
        for i, (w, b) in enumerate(self.layers):
            h = h @ w.T + b
            if i < len(self.layers) - 1:
                h = np.maximum(h, 0.0)
        return h * self.range[-1] + self.mean[-1]
