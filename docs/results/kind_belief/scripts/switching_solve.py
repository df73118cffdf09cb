"""A study, not yet a product option: the QMDP over the intruder's kind with the kind's switch
inside the values. The two kinds' tables of acas-solve-table are each solved as if the kind
never changed, while the belief that mixes them (core.kind_belief) lets either kind become the
other with switch_prob per period: a straight flyer's values never expect it to start turning.
Here both kinds are solved together, each backup reading the successor's utility of its own
kind with 1 - h and of the other kind with h (the co-altitude values and every tau layer alike),
h the belief's switch_prob. Writes OUT/kind_straight/table.npz, OUT/kind_turning/table.npz and
OUT/table.npz (the mixture at the solve's share, whose metadata gives the belief its prior): a
folder acas-eval flies with the belief.
Run: .venv/bin/python docs/results/kind_belief/scripts/switching_solve.py config/table/coherent.yaml OUT [H]
"""
import json
import sys
import time
from pathlib import Path

import torch
from acas_dqn_ros.core.kind_belief import KindBeliefConfig
from acas_dqn_ros.core.table import load_table, save_table
from acas_trainer.config import load_yaml
from acas_trainer.table_solve import SolveConfig, TableSolver, intruder_kinds, kind_mixture
from tqdm import tqdm


def main(config_path: str, out: str, h: float) -> None:
    torch.set_num_threads(1)
    config = SolveConfig.from_dict(load_yaml(config_path))
    kinds = intruder_kinds(config)
    solvers = {name: TableSolver(c, progress=True) for name, c in kinds.items()}
    s, t = solvers["kind_straight"], solvers["kind_turning"]
    q = {name: torch.from_numpy(solver.initial_q()) for name, solver in solvers.items()}
    active = torch.from_numpy(t.active_index)
    start, residuals = time.perf_counter(), []
    bar = tqdm(total=config.max_sweeps, desc="coupled value iteration", unit="sweep")
    while len(residuals) < config.max_sweeps:
        u_s, u_t = s.utility(q["kind_straight"]), t.utility(q["kind_turning"])
        new_s = s.rewards + config.gamma * s.expected_of_utility((1 - h) * u_s + h * u_t)
        new_t = t.rewards + config.gamma * t.expected_of_utility((1 - h) * u_t + h * u_s)
        residual = max(float((new_s - q["kind_straight"][active]).abs().max()),
                       float((new_t - q["kind_turning"][active]).abs().max()))
        q["kind_straight"][active], q["kind_turning"][active] = new_s, new_t
        residuals.append(residual)
        bar.set_postfix(residual=f"{residual:.2e}")
        bar.update(1)
        if residual < config.tolerance:
            break
    bar.close()
    layers = {name: [q[name]] for name in q}
    if config.model.vertical:  # the tau layers, coupled the same way (the separation penalty off)
        keep = set(round(x, 6) for x in config.grid.tau_layers_s(config.model))
        last = dict(q)
        for tau in config.model.tau_layers_s[1:]:
            u_s, u_t = s.utility(last["kind_straight"]), t.utility(last["kind_turning"])
            nxt = {name: torch.zeros_like(q[name]) for name in q}
            nxt["kind_straight"][active] = s.action_rewards + config.gamma * s.expected_of_utility((1 - h) * u_s + h * u_t)
            nxt["kind_turning"][active] = t.action_rewards + config.gamma * t.expected_of_utility((1 - h) * u_t + h * u_s)
            last = nxt
            if round(tau, 6) in keep:
                for name in q:
                    layers[name].append(nxt[name])
    out_dir = Path(out)
    summary = {"kind_switch_prob": h, "sweeps": len(residuals), "final_residual": residuals[-1],
               "converged": residuals[-1] < config.tolerance, "solve_s": round(time.perf_counter() - start, 1)}
    for name, solver in solvers.items():
        values = torch.stack(layers[name]) if config.model.vertical else layers[name][0]
        shape = ((len(layers[name]),) if config.model.vertical else ()) + solver.grid.shape + (solver.n_outputs,)
        save_table(out_dir / name / "table.npz", values.numpy().reshape(shape), config.grid, kinds[name].model,
                   quantize=config.quantize, outputs=solver.space.metadata(), solve_config=kinds[name].to_dict(),
                   solve_summary=summary)
    straight, turning = (load_table(out_dir / name / "table.npz") for name in ("kind_straight", "kind_turning"))
    save_table(out_dir / "table.npz", kind_mixture(straight, turning, config.straight_intruder_share), config.grid,
               config.model, quantize=config.quantize, outputs=turning.metadata["outputs"],
               solve_config=config.to_dict(), solve_summary=summary)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else KindBeliefConfig().switch_prob)
