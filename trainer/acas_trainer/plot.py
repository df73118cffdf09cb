"""acas-plot: the paper's figures from a weights file or a run folder.

policy maps (Fig. 2 head-on, Fig. 4 crossing), reward shape (Fig. 1), training loss
(Fig. 3) and top-down sample encounters with their advisories.
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from acas_dqn_ros.core.actions import ACTION_NAMES, ADVISORY_COLORS, COC, NUM_ACTIONS  # noqa: E402
from acas_dqn_ros.core.advisor import INITIAL_MODE, MODE_NAMES, NUM_MODES, Advisor  # noqa: E402
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig, make_encounter_set  # noqa: E402
from acas_dqn_ros.core.rollouts import simulate  # noqa: E402
from acas_dqn_ros.core.world import world_tracks  # noqa: E402
from acas_dqn_ros.core.model import EncounterModel  # noqa: E402
from acas_dqn_ros.core.policy import CocPolicy  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

# Close to the paper's palette: greens right, white straight, blues/grey left, yellow COC.
ADVISORY_LABELS = ("right 20 deg", "right 10 deg", "straight (0 deg)", "left 10 deg", "left 20 deg",
                   "clear of conflict")


def advisory_legend(ax, **kwargs) -> None:
    handles = [Patch(facecolor=c, edgecolor="0.4", label=f"{n}: {lab}")
               for c, n, lab in zip(ADVISORY_COLORS, ACTION_NAMES, ADVISORY_LABELS)]
    ax.legend(handles=handles, fontsize=7, **kwargs)


def policy_map(advisor: Advisor, psi_deg: float, v_own: float, v_int: float, extent_m: float = 3000.0, n: int = 301,
               mode: int = INITIAL_MODE):
    """The advisor's advisory for an intruder at each (x, y) around the ownship (heading +x),
    with `mode` in force (COC and no sense by default: the first advisory of an encounter)."""
    xs = np.linspace(-extent_m, extent_m, n)
    gx, gy = np.meshgrid(xs, xs)
    states = np.stack([np.hypot(gx, gy), np.arctan2(gy, gx), np.full(gx.shape, np.deg2rad(psi_deg)),
                       np.full(gx.shape, v_own), np.full(gx.shape, v_int)], axis=-1).reshape(-1, 5)
    codes = advisor.decide(states, mode)[0]
    return xs, codes.reshape(gx.shape)


def plot_policy_maps(policies: list[Advisor], psi_deg: float, title: str, path: Path, v_own=10.0, v_int=10.0,
                     extent_m=3000.0, modes: list[int] | None = None) -> Path:
    """One map per advisor (the mode COC/none in force), or, with `modes`, one map per mode
    of the first advisor: what it advises while that mode is in force."""
    panels = [(p, INITIAL_MODE) for p in policies] if modes is None else [(policies[0], m) for m in modes]
    n_cols = min(len(panels), 5)
    n_rows = -(-len(panels) // n_cols)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(6.2 * n_cols, 6 * n_rows), squeeze=False)
    cmap = ListedColormap(ADVISORY_COLORS)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax, (policy, mode) in zip(axes.ravel(), panels):
        xs, codes = policy_map(policy, psi_deg, v_own, v_int, extent_m, mode=mode)
        ax.imshow(codes, origin="lower", extent=(xs[0], xs[-1], xs[0], xs[-1]), cmap=cmap,
                  vmin=-0.5, vmax=NUM_ACTIONS - 0.5, interpolation="nearest")
        ax.plot(0, 0, marker=">", color="k", markersize=10)
        ang = np.deg2rad(psi_deg)
        ax.annotate("", xy=(0.9 * extent_m + 300 * np.cos(ang), 0.85 * extent_m + 300 * np.sin(ang)),
                    xytext=(0.9 * extent_m, 0.85 * extent_m), arrowprops=dict(arrowstyle="->", lw=2))
        margin = policy.coc_margin
        in_force = f", in force: {MODE_NAMES[mode]}" if policy.space.kind == "coherent" else ""
        ax.set_title(f"{policy.name}: {title}{in_force}" + (f", COC margin {margin:g}" if margin else ""),
                     fontsize=10)
        ax.set_xlabel("x, along ownship heading (m)")
        ax.set_ylabel("y, left of ownship (m)")
        advisory_legend(ax, loc="lower left")
    fig.suptitle(f"Best advisory by intruder position (ownship at the centre, heading +x)\n"
                 f"relative heading {psi_deg:.0f} deg, v_own {v_own:.0f} m/s, v_int {v_int:.0f} m/s; "
                 f"arrow: intruder heading", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_reward_shape(model: EncounterModel, path: Path, c_values=(25.0, 50.0, 100.0, 200.0)) -> Path:
    import dataclasses

    fig, ax = plt.subplots(figsize=(7, 4.5))
    r = np.linspace(0, 1500, 600)
    for c in c_values:
        m = EncounterModel(dataclasses.replace(model.config, smoothing_c_m=c))
        ax.plot(r, m.separation_reward(r), label=f"C = {c:.0f} m" + (" (used)" if c == model.config.smoothing_c_m else ""))
    ax.axvline(model.config.r_min_m, color="0.5", ls="--", lw=1, label=f"r_min = {model.config.r_min_m:.0f} m")
    ax.set_xlabel("minimum separation during the step, r_sep (m)")
    ax.set_ylabel("R1")
    ax.set_title("Separation penalty R1 for several smoothing C (paper Fig. 1)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_training_loss(csv_path: Path, path: Path, target_update_every: int | None = None) -> Path:
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    upd = np.array([float(r["update"]) for r in rows])
    loss = np.array([float(r["train/loss"]) for r in rows])
    eps = np.array([float(r["train/epsilon"]) for r in rows])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.semilogy(upd, loss, lw=1, label="training loss (mean per log window)")
    if target_update_every:
        for u in range(target_update_every, int(upd.max()) + 1, target_update_every):
            ax.axvline(u, color="0.85", lw=0.5, zorder=0)
    ax.set_xlabel("gradient updates (grey lines: target network updates)")
    ax.set_ylabel("loss")
    ax2 = ax.twinx()
    ax2.plot(upd, eps, color="tab:orange", lw=1, label="epsilon")
    ax2.set_ylabel("epsilon")
    ax2.set_ylim(0, 1.05)
    lines = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(lines, [h.get_label() for h in lines], loc="upper right")
    ax.set_title("DQN training loss (paper Fig. 3)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sample_encounters(policy, model: EncounterModel, path: Path, n: int = 4, seed: int = 7) -> Path:
    enc = make_encounter_set(EncounterSetConfig("sample", n, seed, miss_max_m=100.0), model)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.8), squeeze=False)
    for col, ax in enumerate(axes[0]):
        for pol, style in ((Advisor(CocPolicy(model.config)), ":"), (policy, "-")):
            roll = simulate(pol, model, enc.initial_states[col:col + 1], enc.noise[:, col:col + 1], record=True)
            own, intr = world_tracks(roll.states, model.config.dt_s)
            own, intr = own[:, 0], intr[:, 0]
            if pol is not policy:
                ax.plot(own[:, 0], own[:, 1], style, color="0.5", lw=1, label="ownship, unequipped (COC)")
                continue
            ax.plot(intr[:, 0], intr[:, 1], "-", color="tab:red", lw=1.2, label="intruder")
            ax.plot(intr[0, 0], intr[0, 1], "o", color="tab:red", ms=4)
            for t, code in enumerate(roll.actions[:, 0]):
                ax.plot(own[t:t + 2, 0], own[t:t + 2, 1], "-", color=ADVISORY_COLORS[code], lw=3,
                        solid_capstyle="butt")
            ax.plot(own[:, 0], own[:, 1], "-", color="k", lw=0.5, label=f"ownship with {policy.name}")
            ax.plot(0, 0, "o", color="k", ms=4)
            alerted = int((roll.actions[:, 0] != COC).sum())
            ax.set_title(f"min sep {roll.min_separation_m[0]:.0f} m, {alerted} alert periods", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.grid(alpha=0.3)
        if col == 0:
            ax.legend(fontsize=7, loc="best")
    advisory_legend(axes[0][-1], loc="lower right")
    fig.suptitle("Sample conflicts: ownship track colored by its advisory, dotted: same encounter unequipped")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_intruder_models(report: dict, path: Path) -> Path:
    """An acas-eval report's policies against each intruder model: NMAC risk ratio (log) and
    reversal rate on the conflict set, one line per policy, the models on the x axis."""
    models = list(report["intruder_models"])
    policies = [n for n in report["intruder_models"][models[0]]["policies"] if n != "COC"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    x = np.arange(len(models))
    for name in policies:
        rr = [report["intruder_models"][m]["policies"][name]["conflict"]["nmac_risk_ratio"] for m in models]
        rev = [report["intruder_models"][m]["policies"][name]["conflict"]["reversal_rate"] for m in models]
        axes[0].plot(x, [max(v, 1e-5) if v is not None else np.nan for v in rr], marker="o", label=name)
        axes[1].plot(x, rev, marker="o", label=name)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("NMAC risk ratio (against COC, same intruder; 0 drawn at 1e-5)")
    axes[1].set_ylabel("reversal rate")
    for ax in axes:
        ax.set_xticks(x, [m.replace("_", " ") for m in models], rotation=30, ha="right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    n = report["intruder_models"][models[0]]["policies"][policies[0]]["conflict"]["encounters"]
    fig.suptitle(f"Policies against each intruder model ({n:,} conflicts each, the same encounters and noise)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def make_all(weights: Path, out_dir: Path, train_log: Path | None = None, target_update_every: int | None = None,
             extra_policies: list | None = None) -> list[Path]:
    from .evaluate_cli import load_advisor

    out_dir.mkdir(parents=True, exist_ok=True)
    policy = load_advisor(weights)
    model = EncounterModel(policy.model_config)
    policies = [policy] + list(extra_policies or [])
    made = [
        plot_policy_maps(policies, 180.0, "head-on (paper Fig. 2)", out_dir / "policy_head_on.png"),
        plot_policy_maps(policies, 90.0, "90 deg crossing (paper Fig. 4)", out_dir / "policy_crossing.png"),
        plot_reward_shape(model, out_dir / "reward_shape.png"),
        plot_sample_encounters(policy, model, out_dir / "sample_encounters.png"),
    ]
    if policy.space.kind == "coherent":
        made += [plot_policy_maps([policy], 180.0, "head-on", out_dir / "policy_modes_head_on.png",
                                  modes=list(range(NUM_MODES))),
                 plot_policy_maps([policy], 90.0, "90 deg crossing", out_dir / "policy_modes_crossing.png",
                                  modes=list(range(NUM_MODES)))]
    if train_log is not None and train_log.exists():
        made.append(plot_training_loss(train_log, out_dir / "training_loss.png", target_update_every))
    return made


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-plot", description=__doc__.split("\n\n")[0])
    parser.add_argument("source", type=Path, help="weights file (.pt), score table (.npz) or run folder (runs/NAME)")
    parser.add_argument("--out", type=Path, default=None, help="folder for the PNGs (default: SOURCE's folder/plots)")
    args = parser.parse_args(argv)
    src = args.source
    train_log, target_every = None, None
    if src.is_dir():
        weights = src / "weights.pt" if (src / "weights.pt").exists() else src / "table.npz"
        train_log = src / "train_log.csv"
        try:
            import yaml
            target_every = int(yaml.safe_load((src / "config.yaml").read_text())["target_update_every"])
        except (OSError, KeyError, TypeError, ValueError):
            target_every = None
        out = args.out or src / "plots"
    else:
        weights = src
        out = args.out or src.parent / "plots"
    try:
        made = make_all(weights, out, train_log, target_every)
    except (OSError, ValueError) as exc:
        print(f"acas-plot: error: {exc}", file=sys.stderr)
        return 2
    for p in made:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
