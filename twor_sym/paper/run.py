"""``run_paper_study``: the paper's question on the 2-R arm, computed, compared with the paper and written out.

With ``trajectories=None`` it is the paper's own study (Section 5.1) with its Section 5.8 and Table 2 checked,
and three studies beyond the paper: the SolidWorks link of Figure 5, the Appendix trajectories, and a quintic
rest-to-rest move to the same target. With given trajectories it is the same comparison on them alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from twor_sym._validate import positive_number
from twor_sym.errors import InvalidArgumentError
from twor_sym.motion import JointPolynomials, paper_trajectory
from twor_sym.paper.comparison import StatedFigure, TableCell, section_5_8, table_2
from twor_sym.paper.data import HOME, POSTURES, SOLIDWORKS_LINK, TARGET
from twor_sym.paper.study import Comparison, PostureRun, compare_postures, target_trajectories
from twor_sym.twor import TwoR


@dataclass(frozen=True)
class StudySection:
    """One comparison of the report: its heading, the title of its figures, the file prefix, the results."""

    key: str
    heading: str
    title: str
    prefix: str
    comparison: Comparison
    runs: dict[str, PostureRun] = field(repr=False)


@dataclass(frozen=True)
class PaperStudy:
    """Everything ``twor-sym paper`` reports: the main study, the paper's figures checked, the extensions."""

    arm: TwoR
    main: StudySection
    section_5_8: list[StatedFigure] | None
    table_2: list[TableCell] | None
    extensions: list[StudySection]
    step: float

    @property
    def sections(self) -> list[StudySection]:
        """The main study, then the extensions."""
        return [self.main, *self.extensions]

    def summary(self) -> dict[str, Any]:
        """``summary.json``: the main comparison, the paper's figures beside the computed, the extensions."""
        out = self.main.comparison.to_json()
        if self.section_5_8 is not None:
            out["paper_section_5_8"] = [vars(r) for r in self.section_5_8]
        if self.extensions:
            out["extensions"] = {s.key: s.comparison.to_json() for s in self.extensions}
        return out


def _section(
    arm: TwoR, key: str, heading: str, title: str, prefix: str, trajs: dict[str, JointPolynomials], step: float
) -> StudySection:
    comparison, runs = compare_postures(arm, trajs, step)
    return StudySection(key, heading, title, prefix, comparison, runs)


def solidworks_arm(arm: TwoR) -> TwoR:
    """``arm`` with both links replaced by the SolidWorks link of the paper's Figure 5."""
    values = arm.named_params()
    for i in (1, 2):
        values |= {f"m{i}": SOLIDWORKS_LINK["m"], f"lc{i}": SOLIDWORKS_LINK["lc"], f"I{i}": SOLIDWORKS_LINK["I"]}
    return TwoR(**values)


def run_paper_study(
    arm: TwoR, trajectories: dict[str, JointPolynomials] | None = None, step: float = 1e-3
) -> PaperStudy:
    """The study on ``arm``: the paper's (``trajectories=None``) or along the given trajectories of each posture.

    ``step`` is the sampling step, s, in (0, 0.05].
    """
    step = positive_number("step (s)", step, 0.05)
    if trajectories is not None:
        missing = [p for p in POSTURES if p not in trajectories]
        if missing:
            raise InvalidArgumentError(f"trajectories need both postures {POSTURES}; missing {missing}")
        main = _section(arm, "custom", "Your study", "your trajectory", "", trajectories, step)
        return PaperStudy(arm, main, None, None, [], step)
    paper = {p: paper_trajectory("section_5_1", p) for p in POSTURES}
    main = _section(
        arm, "section_5_1", "The paper's study (Section 5.1)", "the paper's Section 5.1 trajectories", "", paper, step
    )
    extensions = [
        _section(
            solidworks_arm(arm),
            "solidworks_link",
            "Beyond the paper: the SolidWorks link of Figure 5",
            "SolidWorks link (Figure 5)",
            "solidworks_",
            paper,
            step,
        ),
        _section(
            arm,
            "appendix",
            "Beyond the paper: the Appendix trajectories",
            "the Appendix trajectories",
            "appendix_",
            {p: paper_trajectory("appendix", p) for p in POSTURES},
            step,
        ),
        _section(
            arm,
            "quintic_rest_to_rest",
            "Beyond the paper: a rest-to-rest quintic move to the same target, each elbow",
            "quintic rest-to-rest moves",
            "quintic_",
            target_trajectories(arm, HOME, TARGET, 1.0),
            step,
        ),
    ]
    return PaperStudy(arm, main, section_5_8(main.comparison), table_2(arm), extensions, step)
