"""The front door: the README is a door, its examples work as written, the documentation site covers every page,
its generated pages show what the derivation wrote, and each make target installs what it needs and no more."""

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import twor_sym
from twor_sym.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_the_readme_is_a_door():
    lines = README.splitlines()
    assert len(lines) <= 200, f"the README has {len(lines)} lines; the rest belongs in docs/"
    first_block = re.search(r"```sh\n(.*?)```", README, re.S).group(1).splitlines()
    assert [line.split()[:2] for line in first_block] == [["make", "paper"], ["make", "test"]]
    assert README.index("```sh") < README.index("\n## "), "the two commands come before any section"
    for heading in ("What it is, and what it is not", "What it is checked against", "What it can and cannot do"):
        assert f"## {heading}" in README
    assert "| median" not in README and "µs |" not in README, "benchmark logs belong in docs/performance.md"


def test_the_readme_description_file_derives_and_its_torques_are_the_hand_closed_form(tmp_path, capsys):
    """The README's TOML, derived by the README's command, loaded with the README's keyword: the holding torques at
    q = 0 (both links along x, gravity along -y) are g times the first moments, by hand from the file's numbers."""
    toml = re.search(r"```toml\n(.*?)```", README, re.S).group(1)
    (tmp_path / "arm.toml").write_text(toml)
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "arm"), "--no-compile", "--quiet"]) == 0
    capsys.readouterr()
    with pytest.warns(RuntimeWarning, match="NumPy path"):
        arm = twor_sym.load(tmp_path / "arm", l1=0.45)
    l1, l2, m1, m2, c1, c2, g = 0.45, 0.3, 2.0, 1.0, -0.2, -0.15, 9.81
    x1, x2 = l1 + c1, l1 + l2 + c2  # the centres of mass along x
    expected = [g * (m1 * x1 + m2 * x2), g * m2 * (x2 - l1)]
    assert_allclose(arm.inverse_dynamics(np.zeros(2), np.zeros(2), np.zeros(2)), expected, rtol=1e-12)
    q = np.array([0.7, -0.4])  # and somewhere the two links are not aligned
    s1, s12 = np.cos(q[0]), np.cos(q.sum())
    expected = [g * (m1 * x1 * s1 + m2 * (l1 * s1 + (x2 - l1) * s12)), g * m2 * (x2 - l1) * s12]
    assert_allclose(arm.gravity(q), expected, rtol=1e-12)


def _nav_pages(nav):
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        if isinstance(value, list):
            yield from _nav_pages(value)
        else:
            yield value


def test_every_documentation_page_is_in_the_site_navigation():
    yaml = pytest.importorskip("yaml", reason="PyYAML comes with the docs extra: pip install '.[docs]'")
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    excluded = set(config.get("exclude_docs", "").split())
    pages = {p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")} - excluded
    assert set(_nav_pages(config["nav"])) == pages


def test_the_derivation_page_shows_every_equation_the_derivation_wrote():
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    for tex in sorted((ROOT / "generated" / "latex").glob("*_equations.tex")):
        latex = tex.read_text()
        markdown = hooks.equations_markdown(latex)
        environments = len(re.findall(r"\\begin\{(?:equation|align)\}", latex))
        assert markdown.count("$$") == 2 * environments, tex.name
        assert "\\label" not in markdown
        for body in re.findall(r"\\begin\{equation\}\\label\{[^}]*\}\n(.*?)\n\\end\{equation\}", latex, re.S):
            assert f"$$\n{body.strip()}\n$$" in markdown, tex.name
    # Comments are text: what Markdown or HTML would read in them is escaped.
    out = hooks.equations_markdown("% D-H table (* marks the joint <b>variable</b> | x_1)\n")
    assert out.strip() == r"D-H table (\* marks the joint \<b\>variable\</b\> \| x\_1)"
    # The marker is replaced; without a bench run, the committed record is shown and said to be one.
    page = hooks.on_page_markdown("a\n<!-- bench -->\nb", None, None, None)
    assert "<!--" not in page and ("latest `make bench` run" in page or "recorded with the documentation" in page)


def _dry_run(target: str, tmp_path: Path) -> str:
    make = shutil.which("make")
    if make is None:
        pytest.skip("make is not installed: apt-get install make")
    venv = tmp_path / "venv"  # absent: make -n shows every step a fresh checkout would take
    # As a user's shell would run it, not as a sub-make of `make test` (whose MAKEFLAGS and MAKELEVEL would change
    # what it prints).
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES")}
    run = subprocess.run(
        [make, "--no-print-directory", "-n", target, f"VENV={venv}", f"OUT={tmp_path / 'out'}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_make_paper_installs_the_paper_extra_and_compiles_the_2r_alone(tmp_path):
    steps = _dry_run("paper", tmp_path)
    installs = re.findall(r'pip install [^\n]*-e "\.\[([^\]]*)\]"', steps)
    assert installs == ["paper"], steps
    assert re.search(r"^TWOR_SYM_MODELS=twor \S+ setup.py --quiet build_ext --inplace$", steps, re.M), steps
    assert steps.count("build_ext") == 1, "the C is compiled once"
    assert "TWOR_SYM_MODELS= " in steps, "the editable install compiles nothing"
    assert steps.rstrip().splitlines()[-1].endswith(f"twor-sym paper --out {tmp_path / 'out'}")


def test_make_test_installs_the_test_dependencies_and_compiles_every_model(tmp_path):
    steps = _dry_run("test", tmp_path)
    installs = re.findall(r'pip install [^\n]*-e "\.\[([^\]]*)\]"', steps)
    assert installs == ["derive,test"], steps
    assert re.search(r"^\S+ setup.py --quiet build_ext --inplace$", steps, re.M), steps
    assert "-m pytest" in steps.rstrip().splitlines()[-1]


def test_make_help_lists_the_front_door_targets():
    make = shutil.which("make")
    if make is None:
        pytest.skip("make is not installed: apt-get install make")
    out = subprocess.run([make, "help"], cwd=ROOT, capture_output=True, text=True, timeout=60).stdout
    for target in ("paper", "test", "docs", "derive", "bench", "setup"):
        assert re.search(rf"^  make {target}\s", out, re.M), out
