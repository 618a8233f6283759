"""`policy.onnx`: the deterministic actor with the observation normaliser folded into its first
layer, built node by node with `onnx.helper` from the parameters (no TensorFlow round trip),
plus `policy.json` beside it (observation layout, action scaling, joint order, default pose,
control rate).

    (obs − μ)/σ · W₀ + b₀  =  obs · (W₀/σ) + (b₀ − (μ/σ)·W₀)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from skaterl.deploy.policy import Policy

OPSET = 17


def folded_first_layer(policy: Policy) -> tuple[np.ndarray, np.ndarray]:
    w, b = policy.kernels[0], policy.biases[0]
    scale = 1.0 / policy.obs_std
    return ((w * scale[:, None]).astype(np.float32),
            (b - (policy.obs_mean * scale) @ w).astype(np.float32))


def to_onnx(policy: Policy):
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    w0, b0 = folded_first_layer(policy)
    kernels = [w0] + [np.asarray(k, np.float32) for k in policy.kernels[1:]]
    biases = [b0] + [np.asarray(b, np.float32) for b in policy.biases[1:]]
    nodes, inits = [], []
    x = "obs"
    for i, (w, b) in enumerate(zip(kernels, biases)):
        inits += [numpy_helper.from_array(w, f"W{i}"), numpy_helper.from_array(b, f"b{i}")]
        nodes += [helper.make_node("MatMul", [x, f"W{i}"], [f"mm{i}"]),
                  helper.make_node("Add", [f"mm{i}", f"b{i}"], [f"z{i}"])]
        x = f"z{i}"
        if i < len(kernels) - 1:          # swish(z) = z · sigmoid(z)
            nodes += [helper.make_node("Sigmoid", [x], [f"s{i}"]),
                      helper.make_node("Mul", [x, f"s{i}"], [f"h{i}"])]
            x = f"h{i}"
    n = policy.action_size
    inits += [numpy_helper.from_array(np.array([0], np.int64), "start"),
              numpy_helper.from_array(np.array([n], np.int64), "end"),
              numpy_helper.from_array(np.array([1], np.int64), "axis")]
    nodes += [helper.make_node("Slice", [x, "start", "end", "axis"], ["loc"]),
              helper.make_node("Tanh", ["loc"], ["action"])]
    graph = helper.make_graph(
        nodes, "skaterl_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT,
                                       ["batch", policy.observation_size])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", n])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="skaterl")
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def export(policy: Policy, out: Path) -> Path:
    """Writes `out` (e.g. RUN/policy.onnx), its sidecar `out.with_suffix('.json')` and, beside
    them, policy.npz: the same policy for numpy/JAX (`skaterl.deploy.policy.load`)."""
    import onnx
    out = Path(out)
    policy.save(out.parent)
    onnx.save(to_onnx(policy), str(out))
    sidecar = out.with_suffix(".json")
    if sidecar != out.parent / "policy.json":
        sidecar.write_text((out.parent / "policy.json").read_text())
    return out
