"""Where an advisory cycle's time goes, in-process (no DDS): the core AdvisoryCycle of the
advisory node with 20 intruders offered one by one, as the node does, then step() once per
cycle. Prints the per-cycle cost of offering the 20 states and of the cycle itself (p50, p99;
timed without the profiler), then a cProfile of as many cycles again by cumulative time.

    .venv/bin/python docs/results/bench/tracks/profile_cycle.py [--cycles 2000] [--weights FILE]
"""
from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import time

import numpy as np
import torch

from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.cycle import AdvisoryCycle, CycleLimits, StateReport
from acas_dqn_ros.core.policy import default_policy_path, load_policy_file
from acas_dqn_ros.core.timing import PeriodClock


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--intruders", type=int, default=20)
    parser.add_argument("--weights", help="policy file (default: the shipped network); a network of two kinds "
                                          "adds each track's belief")
    parser.add_argument("--no-profile", action="store_true", help="the timings alone")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as the node
    policy = load_policy_file(args.weights or str(default_policy_path("dqn", "coherent")))
    cycle = AdvisoryCycle(Advisor(policy), PeriodClock(1.0), CycleLimits(max_wait_s=0.05))
    rng = np.random.default_rng(0)
    xy = rng.uniform(-2500, 2500, (args.intruders, 2))
    hd = rng.uniform(-math.pi, math.pi, args.intruders)
    offer_s, step_s = [], []

    def one(t: float) -> None:
        t0 = time.perf_counter()
        cycle.offer_ownship(StateReport("ownship", t, "map", 0.0, 0.0, 0.0, 15.0, 50.0, 0.0), t)
        for i in range(args.intruders):
            cycle.offer_intruder(StateReport(f"intruder_{i}", t, "map", xy[i, 0], xy[i, 1], hd[i], 15.0, 50.0, 0.0), t)
        t1 = time.perf_counter()
        result = cycle.step(t)
        t2 = time.perf_counter()
        assert result is not None and result.valid
        offer_s.append(t1 - t0)
        step_s.append(t2 - t1)

    cycle.step(99.5)
    for k in range(200):  # warm-up
        one(100.0 + k)
    offer_s.clear()
    step_s.clear()
    for k in range(args.cycles):  # timed, without the profiler
        one(1000.0 + k)
    timed = (list(offer_s), list(step_s))
    if args.no_profile:
        args.cycles = 0
    profiler = cProfile.Profile()
    profiler.enable()
    for k in range(args.cycles):
        one(1000.0 + args.cycles + k)
    profiler.disable()
    offer_s[:], step_s[:] = timed
    for name, values in (("offer 1 ownship + %d intruders" % args.intruders, offer_s), ("cycle (step)", step_s)):
        v = np.array(values) * 1e3
        print(f"{name}: p50 {np.percentile(v, 50):.3f} ms, p99 {np.percentile(v, 99):.3f} ms")
    if not args.no_profile:
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
