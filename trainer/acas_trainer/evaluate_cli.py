"""acas-eval: closed-loop Monte Carlo comparison of policies on the same encounters."""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from acas_dqn_ros.core.advisor import DEFAULT_COC_MARGIN, Advisor, policy_reversal_margin
from acas_dqn_ros.core.weights_file import WeightsFileError
from acas_dqn_ros.core.encounter_sets import (DEFAULT_INTRUDER_CLASS, DEFAULT_MIN_CLOSING_MPS, DEFAULT_POST_CPA_S,
                                              INTRUDER_CLASSES, default_sets)
from acas_dqn_ros.core.evaluate import evaluate_policies, format_class_summary, format_report
from acas_dqn_ros.core.intruders import IntruderModel, default_intruder_models
from acas_dqn_ros.core.kind_belief import KindBeliefConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import load_policy_file, with_bands, with_kind_belief


def load_advisor(path: Path, coc_margin: float | None = None, reversal_margin: float | None = None) -> Advisor:
    """A DQN weights file (.pt) or a score table (.npz) with the decision rule, or several
    joined by + (a BandedPolicy: each answers the intruders of its speed band); a margin None
    is the advisory node's default for the policy's kind. Named after its run folder or file,
    plus each margin that is not its default (the node's for its kind; the reversal margin its weights
    file records)."""
    parts = [Path(p) for p in str(path).split("+")]
    if len(parts) > 1:
        policy = with_bands(load_policy_file(parts[0], name=_policy_name(parts[0])), parts[1:],
                            name=_policy_name(parts[0]) + "+bands")
    else:
        policy = load_policy_file(path, name=_policy_name(path))
    kind = policy.output_space.kind
    if reversal_margin is not None and kind != "coherent":
        reversal_margin = None  # a memoryless policy has no mode: its only margin is 0
    advisor = Advisor(policy, coc_margin, reversal_margin=reversal_margin)
    if coc_margin is not None and coc_margin != DEFAULT_COC_MARGIN[kind]:
        advisor.name = f"{advisor.name}+coc{coc_margin:g}"
    if reversal_margin is not None and reversal_margin != policy_reversal_margin(policy):
        advisor.name = f"{advisor.name}+rev{reversal_margin:g}"
    return advisor


def _policy_name(path: Path) -> str:
    if path.is_dir():  # a solve's run folder over the intruder's kind, flown with its online belief
        return f"{path.name}+belief"
    return path.parent.name if path.stem in ("weights", "table") else path.stem


CLASS_WORLD_FIELDS = {"own_speed_min_mps", "own_speed_max_mps", "range_max_m"}
"""Fields every set's world takes from its traffic class (IntruderClass.world), whatever the policy's."""
REWARD_FIELDS = {"r_min_m", "smoothing_c_m", "separation_weight", "nmac_penalty", "nmac_smoothing_m",
                 "bank_penalty_per_deg2", "alert_penalty"}


def intruder_models(names: list[str] | None, intruder_policy: Path | None = None) -> list[IntruderModel]:
    """Intruder models by name: the evaluator's defaults (default_intruder_models), or
    random_turn_<SD>deg for any bank noise; with intruder_policy, one more: equipped_other,
    the intruder running that file."""
    defaults = {m.name: m for m in default_intruder_models()}
    chosen = []
    for name in names or list(defaults):
        if name in defaults:
            chosen.append(defaults[name])
        elif name.startswith("random_turn_") and name.endswith("deg"):
            try:
                sd = float(name[len("random_turn_"):-3])
            except ValueError:
                raise ValueError(f"intruder model {name!r}: random_turn_<SD>deg needs a number") from None
            chosen.append(IntruderModel.of(name, "random_turn", bank_noise_deg=sd))
        else:
            raise ValueError(f"unknown intruder model {name!r}: one of {', '.join(defaults)}, or random_turn_<SD>deg")
    if "straight" not in [m.name for m in chosen]:
        chosen.insert(0, defaults["straight"])
    if intruder_policy is not None:
        chosen.append(IntruderModel("equipped_other", "equipped", policy=str(intruder_policy)))
    return chosen


def evaluate_run(weights: Path, out_json: Path, n_encounters: int, seed: int = 12345) -> dict:
    """The end-of-run report: the policy with the node's default decision rule, and greedy."""
    policies = [load_advisor(weights)]
    if policies[0].coc_margin != 0.0:
        policies.append(load_advisor(weights, 0.0))
    model = EncounterModel(policies[0].model_config)
    report = evaluate_policies(policies, model, default_sets(n_encounters, seed))
    out_json.write_text(json.dumps(report, indent=2))
    print(format_report(report))
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="acas-eval", description="Closed-loop Monte Carlo evaluation of policies in the core encounter "
        "model. Every policy flies the same encounters with the same noise; COC (unequipped) is the reference.")
    parser.add_argument("weights", nargs="+", type=Path,
                        help="policy files: DQN weights (.pt), score tables (.npz), or the run folder of a table solve over the "
                             "intruder's kind (acas-solve-table with straight_intruder_share: its two kinds' tables mixed per "
                             "intruder by a belief updated from its track); A+B+C flies files side by side, "
                             "each answering the intruders of its own speed band (the node's envelope_bands)")
    parser.add_argument("--encounters", type=int, default=100_000, help="encounters per set")
    parser.add_argument("--seed", type=int, default=12345, help="seed of the encounter sets and their noise")
    parser.add_argument("--t-cpa", type=float, nargs=2, default=(40.0, 80.0), metavar=("MIN_S", "MAX_S"),
                        help="window of the straight-line closest approach (conflict and benign sets)")
    parser.add_argument("--conflict-miss", type=float, nargs=2, default=(0.0, 150.0), metavar=("MIN_M", "MAX_M"),
                        help="straight-line miss distance of conflicts")
    parser.add_argument("--flat", action="store_true",
                        help="only the co-altitude sets (conflict, benign): no vertically converging conflicts and "
                             "no vertically separated traffic")
    parser.add_argument("--benign-miss", type=float, nargs=2, default=(1500.0, 3000.0), metavar=("MIN_M", "MAX_M"),
                        help="straight-line miss distance of benign encounters")
    parser.add_argument("--min-closing-mps", type=float, default=DEFAULT_MIN_CLOSING_MPS, metavar="MPS",
                        help="smallest closing speed of an encounter; slower draws are redrawn (default "
                             f"{DEFAULT_MIN_CLOSING_MPS:g}; before issue 26 it was 5, which left slow overtakes out)")
    parser.add_argument("--post-cpa-s", type=float, default=DEFAULT_POST_CPA_S, metavar="S",
                        help="time flown past the latest straight-line closest approach (default "
                             f"{DEFAULT_POST_CPA_S:g}; before issue 26 it was 40, which cut re-encounters off)")
    parser.add_argument("--traffic", nargs="+", default=[DEFAULT_INTRUDER_CLASS], metavar="CLASS",
                        choices=list(INTRUDER_CLASSES) + ["all"],
                        help="the intruder classes to fly, each on its own sets, reported side by side: "
                             + "; ".join(f"{name} {c.intruder_speed_mps[0]:g}-{c.intruder_speed_mps[1]:g} m/s "
                                         f"({c.description})" for name, c in INTRUDER_CLASSES.items())
                             + f"; all: every one (default {DEFAULT_INTRUDER_CLASS}; ownship 10-20 m/s in each, see --own-speed)")
    parser.add_argument("--own-speed", type=float, nargs=2, default=None, metavar=("MIN_MPS", "MAX_MPS"),
                        help="the ownship's ground speeds, drawn and flown, in every class's sets (default: the "
                             "class's, 10-20 m/s); an ownship outside the policy's envelope is answered as its "
                             "edge, as the node clamps speeds within its tolerance")
    parser.add_argument("--track-history-periods", type=int, default=0, metavar="K",
                        help="periods each intruder's track was seen before its encounter starts, flown by its "
                             "model: what a policy with a belief over the intruder's kind (a kind folder) has read "
                             "at the start (default 0: the belief starts at its prior); other policies ignore it")
    parser.add_argument("--coc-margin", type=float, nargs="+", default=None, metavar="Q",
                        help="evaluate each policy with these online costs in favour of COC (0: greedy, the "
                             "paper); default: the advisory node's default for the policy's kind "
                             f"({', '.join(f'{k} {v:g}' for k, v in DEFAULT_COC_MARGIN.items())})")
    parser.add_argument("--reversal-margin", type=float, nargs="+", default=None, metavar="Q",
                        help="evaluate each coherent policy with these online costs against a reversal (Q units on "
                             "top of the policy's own reversal cost, against the intruders of its main band; 0: the "
                             "policy's costs alone); default: the margin the policy's weights file records, as the "
                             "advisory node flies it (0 if none)")
    parser.add_argument("--kind-switch-prob", type=float, nargs="+", default=None, metavar="H",
                        help="fly each policy over the intruder's kind (a kind folder, a network of both kinds) "
                             "with its belief's switch probability per period set to each of these (the belief "
                             "stays within [H, 1 - H]; default: the policy's, "
                             f"{KindBeliefConfig().switch_prob:g}); other policies fly once, as they are")
    parser.add_argument("--intruders", nargs="+", default=None, metavar="MODEL",
                        help="intruder models to fly every policy against, on the same encounters and noise "
                             f"(default: all of {', '.join(m.name for m in default_intruder_models())}; also "
                             "random_turn_<SD>deg for any bank noise); the straight intruder is always included")
    parser.add_argument("--intruder-policy", type=Path, default=None, metavar="FILE",
                        help="also fly against an intruder equipped with this policy file (model equipped_other)")
    parser.add_argument("--json", type=Path, default=None, help="write the report here")
    parser.add_argument("--plot", type=Path, default=None, metavar="PNG",
                        help="plot every policy's NMAC risk ratio and reversal rate against each intruder model")
    args = parser.parse_args(argv)
    if args.own_speed is not None and not 0.0 < args.own_speed[0] <= args.own_speed[1]:
        parser.error(f"--own-speed must be MIN MAX with 0 < MIN <= MAX (own_speed_mps; got {args.own_speed[0]:g} "
                     f"{args.own_speed[1]:g})")
    if args.track_history_periods < 0:
        parser.error(f"--track-history-periods must be >= 0 (got {args.track_history_periods})")
    try:
        policies = []
        reversal_margins = args.reversal_margin or [None]
        for p in args.weights:
            for m in args.coc_margin or [None]:
                first = load_advisor(p, m, reversal_margins[0])
                margins = reversal_margins if first.space.kind == "coherent" else reversal_margins[:1]
                for j, r in enumerate(margins):  # a memoryless policy has one reversal margin, 0
                    advisor = first if j == 0 else load_advisor(p, m, r)
                    if advisor.kind_belief is None or args.kind_switch_prob is None:
                        policies.append(advisor)
                        continue
                    for i, h in enumerate(args.kind_switch_prob):
                        flown = advisor if i == 0 else load_advisor(p, m, r)
                        with_kind_belief(flown.policy, switch_prob=h)
                        flown.name = f"{flown.name}+switch{h:g}"
                        policies.append(flown)
        intruders = intruder_models(args.intruders, args.intruder_policy)
        intruder_advisors = ({str(args.intruder_policy): load_advisor(args.intruder_policy)}
                             if args.intruder_policy else {})
    except (WeightsFileError, ValueError, OSError) as exc:
        print(f"acas-eval: error: {exc}", file=sys.stderr)
        return 2
    first = policies[0].model_config.to_dict()
    differ = sorted({k for p in policies for k, v in p.model_config.to_dict().items() if first.get(k) != v})
    if differ:
        # what a policy believes about the intruder only shaped it: the intruder flown is the
        # --intruders model's, the reward fields only enter mean_total_reward, every set's
        # world takes the speeds and the range from its traffic class, and clips its speed walk
        belief = {k for k in differ if k.startswith("intruder_") or k in REWARD_FIELDS or k in CLASS_WORLD_FIELDS
                  or k in ("tau_max_s", "vertical_threshold_m", "speed_noise_edge_sds")}
        if set(differ) - belief:
            print(f"acas-eval: warning: the policies were made for different encounter models ({', '.join(differ)}); "
                  "flying the first one's", file=sys.stderr)
        else:
            print(f"acas-eval: note: the policies were made for different intruder beliefs, rewards "
                  f"or envelopes ({', '.join(differ)}); every one flies the same dynamics, traffic and intruder "
                  "models, and mean_total_reward is the first one's reward", file=sys.stderr)
    model = EncounterModel(policies[0].model_config)
    classes = list(INTRUDER_CLASSES) if "all" in args.traffic else list(dict.fromkeys(args.traffic))
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        print(f"acas-eval: error: two policies share a name ({names}); put them in differently named files",
              file=sys.stderr)
        return 2
    start = time.perf_counter()
    reports = {}
    for traffic in classes:
        sets = default_sets(args.encounters, args.seed, tuple(args.t_cpa), tuple(args.conflict_miss),
                            tuple(args.benign_miss), args.flat, args.min_closing_mps, args.post_cpa_s, traffic,
                            None if args.own_speed is None else tuple(args.own_speed), args.track_history_periods)
        reports[traffic] = evaluate_policies(policies, model, sets, intruders, intruder_advisors)
        if len(classes) > 1:
            print(f"\n== traffic {traffic} ==")
            print(format_report(reports[traffic]))
    elapsed = time.perf_counter() - start
    n_flown = sum(len(r["sets"]) * args.encounters * len(r["policies"]) * len(intruders) for r in reports.values())
    timing = {"wall_s": round(elapsed, 2), "encounters_flown": n_flown, "encounters_per_s": round(n_flown / elapsed, 1)}
    if len(classes) == 1:
        report = reports[classes[0]]
        report["timing"] = timing
        print(format_report(report))
    else:
        report = {"traffic_classes": reports, "timing": timing}
        print("\n== every class side by side (straight intruder) ==")
        print(format_class_summary(reports))
    print(f"\n{n_flown:,} encounters flown in {elapsed:.1f} s ({n_flown / elapsed:,.0f}/s)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
        print(f"report: {args.json}")
    if args.plot:
        from .plot import plot_intruder_models
        print(f"plot: {plot_intruder_models(reports[classes[0]], args.plot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
