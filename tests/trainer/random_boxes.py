"""The verifier's check against dense samples on random networks and random boxes, shared by
the tests of networks with computed inputs and of folded networks."""
from __future__ import annotations

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.properties import Property
from acas_trainer.verify import VerifyOptions
from acas_trainer.verify_cli import verify_property

DEGREES = np.array([1.0, 180.0 / np.pi, 180.0 / np.pi, 1.0, 1.0])
BOX_NAMES = ("range_m", "theta_deg", "psi_deg", "v_own_mps", "v_int_mps")


def _prop(box, claim) -> Property:
    return Property("p", "", {k: tuple(v) for k, v in box.items()}, claim)


def check_random_boxes(policies, rng: np.random.Generator, half_width, boxes_per_policy: int = 2) -> dict:
    """For each policy, random boxes (half_width around a random state): the claim "one of the
    advisories a sample of the box shows" is never proven where a second, independent sample
    breaks it, and the same claim less its rarest advisory is never proven, its counterexamples
    real states of the box that break it. Returns the counts: proven, proven after splits,
    counterexamples (the caller asserts enough of each happened)."""
    model = EncounterModel(EncounterModelConfig())
    low, high = model.state_low, model.state_high
    counts = {"proven": 0, "proven_after_splits": 0, "counterexamples": 0}
    for policy in policies:
        for _ in range(boxes_per_policy):
            centre = model.random_states(1, rng)[0]
            lo = np.maximum(low, centre - half_width)
            hi = np.minimum(high, centre + half_width)
            box = {name: [a, b] for name, a, b in zip(BOX_NAMES, lo * DEGREES, hi * DEGREES)}
            codes, _ = policy.decide(rng.uniform(lo, hi, (20_000, 5)), 0)
            present, seen = np.unique(codes, return_counts=True)
            shown = _prop(box, {"advisory_in": [ACTION_NAMES[c] for c in present]})
            r = verify_property(policy, shown, VerifyOptions(time_limit_s=5.0), low, high)
            if r["verdict"] == "proven":
                check_codes, check_q = policy.decide(rng.uniform(lo, hi, (50_000, 5)), 0)
                assert not shown.violated(check_codes, check_q).any(), box
                counts["proven"] += 1
                counts["proven_after_splits"] += r["boxes"] > 1
            if len(present) > 1:
                fewer = _prop(box, {"advisory_in": [ACTION_NAMES[c] for c in present if c != present[np.argmin(seen)]]})
                r = verify_property(policy, fewer, VerifyOptions(time_limit_s=5.0), low, high)
                assert r["verdict"] != "proven", box
                if r["verdict"] == "counterexample":
                    state = np.array(r["counterexample"]["state_si"])
                    assert (state >= lo - 1e-9).all() and (state <= hi + 1e-9).all()
                    assert fewer.violated(*policy.decide(state, 0))[0]
                    counts["counterexamples"] += 1
    return counts
