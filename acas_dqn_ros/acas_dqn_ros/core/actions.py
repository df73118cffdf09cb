"""The action table and the state layout: the single definition every part imports.

Actions follow the paper's order (section II.B). Positive bank is a left turn, negative a
right turn. Clear-of-conflict (COC) leaves the pilot free; it is the last action.
"""
from __future__ import annotations

import numpy as np

ACTION_NAMES: tuple[str, ...] = ("RIGHT_20", "RIGHT_10", "STRAIGHT", "LEFT_10", "LEFT_20", "COC")
"""Advisory names in the paper's action order; the index is the advisory code."""

ACTION_BANK_DEG: tuple[float | None, ...] = (-20.0, -10.0, 0.0, 10.0, 20.0, None)
"""Advised bank of each action in degrees; None for clear-of-conflict."""

NUM_ACTIONS = len(ACTION_NAMES)
COC = ACTION_NAMES.index("COC")
STRAIGHT = ACTION_NAMES.index("STRAIGHT")

# Advised bank used by the dynamics mean and the bank penalty R2; COC has mean 0.
BANK_MEAN_DEG = np.array([0.0 if b is None else b for b in ACTION_BANK_DEG], dtype=np.float64)
IS_ALERT = np.array([b is not None for b in ACTION_BANK_DEG], dtype=bool)
# +1 left, -1 right, 0 straight or COC: what a reversal is measured on.
TURN_SENSE = np.sign(BANK_MEAN_DEG).astype(np.int8)
# The advisory seen in a left/right mirror (RIGHT_20 <-> LEFT_20, ...; STRAIGHT and COC stay).
MIRROR_ACTION = np.array([next(b for b in range(len(ACTION_BANK_DEG))
                               if IS_ALERT[b] == IS_ALERT[a] and BANK_MEAN_DEG[b] == -BANK_MEAN_DEG[a])
                          for a in range(len(ACTION_BANK_DEG))], dtype=np.int64)

STATE_NAMES: tuple[str, ...] = ("range_m", "theta_rad", "psi_rad", "v_own_mps", "v_int_mps")
"""State layout (paper II.A): range, bearing of the intruder from the ownship heading
(counter-clockwise positive, so an intruder on the right has theta < 0), intruder heading
relative to the ownship heading, ownship ground speed, intruder ground speed."""

STATE_UNITS: tuple[str, ...] = ("m", "rad", "rad", "m/s", "m/s")
STATE_DIM = len(STATE_NAMES)
RANGE, THETA, PSI, V_OWN, V_INT = range(STATE_DIM)


def action_table() -> list[dict]:
    """The action table as plain data, written into checkpoints and exports."""
    return [
        {"code": i, "name": name, "bank_deg": bank}
        for i, (name, bank) in enumerate(zip(ACTION_NAMES, ACTION_BANK_DEG))
    ]


INVALID_CODE = 255
"""Code of an advisory that must not be followed (acas_msgs_py Advisory.INVALID)."""
INVALID_LABEL = "INVALID"
"""What an advisory that must not be followed is called wherever advisories are shown."""


def advisory_label(code: int, valid: bool = True) -> str:
    """The name of an advisory as shown to people: its action name, or INVALID."""
    return ACTION_NAMES[code] if valid and 0 <= code < NUM_ACTIONS else INVALID_LABEL


ADVISORY_COLORS: tuple[str, ...] = ("#1b7f3b", "#8fd18f", "#f4f4f4", "#8fb8e8", "#5a5a8c", "#f2d94e")
"""One colour per advisory (action order), used by every plot and by the RViz markers."""
INVALID_COLOR = "#e02020"


def advisory_rgb(code: int, valid: bool = True) -> tuple[float, float, float]:
    """An advisory's colour as RGB in 0..1 (RViz markers)."""
    hex_color = ADVISORY_COLORS[code] if valid and 0 <= code < NUM_ACTIONS else INVALID_COLOR
    return tuple(int(hex_color[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
