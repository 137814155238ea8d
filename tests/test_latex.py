"""The LaTeX export compiles, and what it says is what was derived (parsed back with SymPy's LaTeX parser)."""

import re
import shutil
import subprocess

import pytest
import sympy as sp
from conftest import require_tool
from sympy.parsing.latex import parse_latex

from derive import dynamics
from derive.model import planar_2r
from twor_sym import backends

TEX = "apt-get install texlive-latex-base texlive-latex-recommended (make test does it when run as root)"


@pytest.mark.parametrize("model", ["twor", "threer", "puma560", "stanford", "panda"])
def test_document_compiles_with_pdflatex_without_overfull_boxes(tmp_path, model):
    pdflatex = require_tool("pdflatex", TEX)
    equations, document = backends.latex_files(model)
    shutil.copy(equations, tmp_path)
    shutil.copy(document, tmp_path)
    run = subprocess.run(
        [pdflatex, "-interaction=nonstopmode", "-halt-on-error", document.name],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stdout[-3000:]
    assert (tmp_path / f"{model}_document.pdf").stat().st_size > 10_000
    log = (tmp_path / f"{model}_document.log").read_text(errors="replace")
    overfull = [line for line in log.splitlines() if line.startswith("Overfull")]
    assert not overfull, overfull[:5]


def test_document_has_sections_and_the_derivation_steps():
    text = backends.latex_files()[1].read_text()
    for heading in (
        "The model",
        "Forward kinematics",
        "Inverse kinematics",
        "Energies and the Lagrangian",
        "The Euler--Lagrange equations",
    ):
        assert f"\\section{{{heading}}}" in text
    assert "Elbow up" in text and "Elbow down" in text
    assert "[paper, eq.~(3)]" in text and "[paper, eqs.~(28) and (29)]" in text
    assert text.count("\\frac{d}{dt}\\frac{\\partial L}") >= 2 and "16.92" in text


def _equation(name: str) -> str:
    tex = backends.latex_files()[0].read_text()
    match = re.search(r"\\label\{eq:twor:" + name + r"\}\n.* = (.*)\n", tex)  # after the last " = "
    assert match, name
    return match.group(1)


def _parse(latex: str, arm) -> sp.Expr:
    """Parse an exported equation: rename the dotted angles and l_{ci} for the parser, then map back."""
    for i in (1, 2):
        latex = latex.replace(rf"\ddot{{\theta}}_{{{i}}}", f"A_{{{i}}}").replace(
            rf"\dot{{\theta}}_{{{i}}}", f"B_{{{i}}}"
        )
        latex = latex.replace(f"l_{{c{i}}}", f"k_{{{i}}}")
    latex = re.sub(r"(?<=[}\w]) \\left\(", r" \\cdot \\left(", latex)  # a symbol before ( is a product here
    expr = parse_latex(latex)
    by_name = {str(p): p for p in arm.params}
    q1, q2 = arm.q
    subs = {
        "g": by_name["g"],
        "c_{1}": sp.cos(q1),
        "c_{2}": sp.cos(q2),
        "s_{1}": sp.sin(q1),
        "s_{2}": sp.sin(q2),
        "c_{12}": sp.cos(q1 + q2),
        "s_{12}": sp.sin(q1 + q2),
    }
    for i in (1, 2):
        subs.update(
            {
                f"A_{{{i}}}": arm.ddq[i - 1],
                f"B_{{{i}}}": arm.dq[i - 1],
                f"k_{{{i}}}": by_name[f"lc{i}"],
                f"l_{{{i}}}": by_name[f"l{i}"],
                f"m_{{{i}}}": by_name[f"m{i}"],
                f"I_{{{i}}}": by_name[f"I{i}"],
            }
        )
    mapping = {s: subs[str(s)] for s in expr.free_symbols}
    return expr.xreplace(mapping)


@pytest.mark.parametrize(
    ("name", "derived"),
    [
        ("tau1", lambda arm: dynamics.euler_lagrange_torques(arm)[0]),
        ("tau2", lambda arm: dynamics.euler_lagrange_torques(arm)[1]),
        ("K1", lambda arm: dynamics.kinetic_energies(arm)[0]),
        ("K2", lambda arm: dynamics.kinetic_energies(arm)[1]),
        ("V1", lambda arm: dynamics.potential_energies(arm)[0]),
        ("V2", lambda arm: dynamics.potential_energies(arm)[1]),
        ("L", lambda arm: dynamics.lagrangian(arm)),
    ],
)
def test_exported_equation_parses_back_to_the_derivation(name, derived):
    arm = planar_2r()
    parsed = _parse(_equation(name), arm)
    assert sp.expand(sp.expand_trig(parsed - derived(arm))) == 0
