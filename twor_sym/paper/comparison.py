"""The paper's printed figures beside the computed ones: Section 5.8 and Table 2, each value classified."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from twor_sym.motion import paper_trajectory
from twor_sym.paper.data import PAPER_SECTION_5_8, PAPER_TABLE_2, TABLE_2_COLUMNS, classify
from twor_sym.paper.study import Comparison
from twor_sym.twor import TwoR


@dataclass(frozen=True)
class StatedFigure:
    """One figure stated in Section 5.8 beside the computed value."""

    quantity: str
    unit: str
    paper: str
    computed: float
    difference: float
    status: str


@dataclass(frozen=True)
class TableCell:
    """One cell of Table 2 beside the recomputed value."""

    time_s: float
    posture: str
    column: str
    paper: str
    computed: float
    status: str


def section_5_8(comparison: Comparison) -> list[StatedFigure]:
    """The paper's Section 5.8 figures beside the computed ones, each classified ok/truncated/sign/error."""
    rows = []
    for where, what, stated, unit in PAPER_SECTION_5_8:
        computed = comparison.value(where)
        rows.append(StatedFigure(what, unit, stated, computed, computed - float(stated), classify(stated, computed)))
    return rows


def table_2(arm: TwoR) -> list[TableCell]:
    """Table 2 recomputed from the Section 5.1 trajectories beside the printed values, each cell classified."""
    out = []
    for printed in PAPER_TABLE_2:
        t = float(printed[0])
        for k, posture in enumerate(("elbow_down", "elbow_up")):
            q, _, _ = paper_trajectory("section_5_1", posture).evaluate(np.array([t]))
            p = arm.fk(q)[0]
            computed = [float(np.degrees(q[0, 0])), float(np.degrees(q[0, 1])), float(p[0]), float(p[1])]
            for name, text, value in zip(TABLE_2_COLUMNS, printed[1 + 4 * k : 5 + 4 * k], computed):
                out.append(TableCell(t, posture, name, text, value, classify(text, value)))
    return out
