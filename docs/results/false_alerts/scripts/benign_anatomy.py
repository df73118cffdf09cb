"""Where a policy alerts on the evaluator's benign set: for each alerted encounter, the state at
its first alert (range, closing speed, time to the straight-line closest approach from there,
that approach's miss) and how close the same encounter came flown COC on the same noise.
Run: .venv/bin/python docs/results/false_alerts/scripts/benign_anatomy.py N POLICY [--seed S] [--plot PNG]
(--plot: the share of the set alerted against COC's closest approach)
"""
import argparse
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.encounter_sets import default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import CocPolicy
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.statistics import IS_ALERT
from acas_trainer.evaluate_cli import load_advisor


def straight_line_cpa(states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closing speed (m/s), time to the closest approach (s, >= 0) and its miss (m) of
    relative states (R, theta, psi, v_own, v_int), both aircraft flying straight."""
    r, th, psi, vo, vi = states.T
    p = r[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
    v = np.stack([vi * np.cos(psi) - vo, vi * np.sin(psi)], axis=1)
    vv = np.maximum(np.sum(v * v, axis=1), 1e-9)
    t = np.maximum(-np.sum(p * v, axis=1) / vv, 0.0)
    miss = np.linalg.norm(p + v * t[:, None], axis=1)
    closing = -np.sum(p * v, axis=1) / np.maximum(r, 1e-9)
    return closing, t, miss


def quantiles(x: np.ndarray) -> str:
    if len(x) == 0:
        return "-"
    q = np.quantile(x, [0.1, 0.25, 0.5, 0.75, 0.9])
    return " / ".join(f"{v:.0f}" for v in q)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int)
    ap.add_argument("policy")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--plot", help="PNG: the set's encounters and the alerted ones by COC's closest approach")
    args = ap.parse_args()
    advisor = load_advisor(Path(args.policy))
    model = EncounterModel(advisor.model_config)
    cfg = [s for s in default_sets(args.n, seed=args.seed, flat=True) if s.name == "benign"][0]
    world = world_model(cfg, model)
    enc = make_encounter_set(cfg, world)
    coc = simulate(Advisor(CocPolicy(model.config)), world, enc.initial_states, enc.noise)
    run = simulate(advisor, world, enc.initial_states, enc.noise, record=True)
    alert = IS_ALERT[run.actions]  # (T, N)
    alerted = alert.any(axis=0)
    first = np.argmax(alert, axis=0)
    idx = np.flatnonzero(alerted)
    s_first = run.states[first[idx], idx]
    closing, t_cpa, miss = straight_line_cpa(s_first)
    coc_sep = coc.min_separation_m
    n = args.n
    print(f"{advisor.name}: benign set, {n} encounters (seed {cfg.seed}, drone traffic, straight intruder)")
    print(f"alerted {alerted.mean():.3f}; COC's closest approach on the same noise: "
          f"< 152.4 m {np.mean(coc_sep < 152.4):.4f}, < 500 m {np.mean(coc_sep < 500):.3f}, "
          f"< 1000 m {np.mean(coc_sep < 1000):.3f}")
    for lo, hi in ((0, 152.4), (152.4, 500), (500, 1000), (1000, 1500), (1500, np.inf)):
        band = (coc_sep >= lo) & (coc_sep < hi)
        print(f"  COC closest {lo:>6.0f}-{hi:<6.0f} m: {band.mean():.3f} of the set, "
              f"alerted {alerted[band].mean() if band.any() else 0:.3f} of them, "
              f"{np.sum(alerted & band) / n:.3f} of the set")
    print(f"first alert at period (median) {np.median(first[idx]):.0f}; quantiles 10/25/50/75/90 %:")
    print(f"  range at the first alert (m):            {quantiles(s_first[:, 0])}")
    print(f"  closing speed there (m/s):               {quantiles(closing)}")
    print(f"  straight-line time to CPA from there (s): {quantiles(t_cpa)}")
    print(f"  straight-line miss from there (m):        {quantiles(miss)}")
    print(f"  policy's own closest approach (m):        {quantiles(run.min_separation_m[idx])}")
    print(f"  COC's closest approach (m):               {quantiles(coc_sep[idx])}")
    clear = coc_sep[idx] >= 500
    print(f"alerted with COC clear of 500 m: {clear.sum() / n:.3f} of the set; at their first alert the "
          f"straight-line miss < 500 m in {np.mean(miss[clear] < 500):.2f} of them")
    if args.plot:
        plot(coc_sep, alerted, advisor.name, args.plot)


def plot(coc_sep: np.ndarray, alerted: np.ndarray, name: str, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    edges = np.arange(0.0, 2001.0, 50.0)
    n = len(coc_sep)
    in_bin = np.histogram(coc_sep, edges)[0]
    alerted_in_bin = np.histogram(coc_sep[alerted], edges)[0]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    top.step(edges[:-1], alerted_in_bin / np.maximum(in_bin, 1), where="post", color="tab:red")
    top.set_ylabel("share alerted")
    top.set_title(f"{name} on the benign set: {alerted.mean():.3f} alerted, "
                  f"{np.mean(coc_sep < 500):.3f} lose separation flown COC")
    bottom.bar(edges[:-1], in_bin / n, width=50, align="edge", color="0.8", label="benign encounters")
    bottom.bar(edges[:-1], alerted_in_bin / n, width=50, align="edge", color="tab:red", label="alerted")
    bottom.set_ylabel("share of the set per 50 m")
    bottom.set_xlabel(f"closest approach flown COC on the same noise (m; {np.mean(coc_sep >= 2000):.2f} "
                      "of the set beyond 2 km)")
    bottom.legend(fontsize=8)
    for ax in (top, bottom):
        ax.axvline(500, color="k", ls="--", lw=1)
    top.text(510, 0.9, "loss of separation (500 m)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
