"""The paper's study: elbow up against elbow down on its 2-R arm, its printed figures checked, a report written.

Rooms: ``data`` (what the paper prints), ``study`` (one comparison of the postures, typed results),
``comparison`` (Section 5.8 and Table 2 beside the computed values), ``run`` (the whole study), ``figures``
(matplotlib and Pillow, the ``paper`` extra) and ``report`` (CSV, and the Markdown and HTML reports from
Jinja2 templates).
"""

from twor_sym.paper.report import write_paper_study
from twor_sym.paper.run import PaperStudy, StudySection, run_paper_study

__all__ = ["PaperStudy", "StudySection", "run_paper_study", "write_paper_study"]
