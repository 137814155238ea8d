"""Text from a description file is data in every language it reaches; names are checked against the generated code.

The hostile strings are built from the delimiters and escapes of each output language (Python, C, XML, LaTeX),
and the hostile names from the reserved words and from the templates themselves, not from a short hand list.
"""

import keyword
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import REPO, error_lines, require_tool

from derive import names
from derive.codegen import environment
from derive.description import DescriptionError, parse_description
from derive.escaping import TemplateEscapeError
from derive.model import UserText
from twor_sym.cli import main
from twor_sym.export import export_mjcf, export_urdf
from twor_sym.models import load

# The delimiters, comment markers and escapes of every language a description's text reaches.
DELIMITERS = {
    "python": ['"""', "'''", '"', "'", "\\", "\\N{BULLET}", "\\x00", "{", "}", "#", "\\\\"],
    "c": ["*/", "/*", "//", "\\", '"', "??/", "??=", "?", "%s", "%n"],
    "xml": ["--", "-->", "<!--", "]]>", "&", "&amp;", "<", ">", "-"],
    "latex": ["\\", "&", "%", "#", "_", "{", "}", "$", "~", "^", "^^J", "<", ">", "\\end{document}"],
    "unicode": ["é", "ω", "漢", "🤖", "\u200b"],
}
# The issue's own payload: a title that ran a command when the generated module was imported.
PAYLOAD = 'x""" + str(__import__("os").system("touch PWNED")) + """'
# A title is one printable line of at most 200 characters: the payload and one delimiter of each kind.
TITLE = PAYLOAD + " */ /* ??/ \\ -- --> <!-- ]]> & % # _ { } $ ~ ^^J é 漢 🤖 end-"
DOCS = {
    "m1": "mass of link 1\nsecond line\t" + "".join(DELIMITERS["python"]) + PAYLOAD,
    "l1": "length " + " ".join(DELIMITERS["c"] + DELIMITERS["xml"]),
    "iz": "inertia " + " ".join(DELIMITERS["latex"] + DELIMITERS["unicode"]),
    "cx": " ".join(d for group in DELIMITERS.values() for d in group),
}


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string (the test writes the file a user would)."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ch == "\x7f":
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


HOSTILE_ARM = f"""
name = "hostile"
title = {_toml_string(TITLE)}

[[joint]]
a = {{ symbol = "l1", value = 0.4, doc = {_toml_string(DOCS["l1"])} }}
mass = {{ symbol = "m1", value = 1.0, doc = {_toml_string(DOCS["m1"])} }}
com = [{{ symbol = "cx", value = -0.2, doc = {_toml_string(DOCS["cx"])} }}, 0.0, 0.0]
inertia = {{ xx = 0.005, yy = 0.006, zz = {{ symbol = "iz", value = 0.01, doc = {_toml_string(DOCS["iz"])} }} }}

[[joint]]
a = 0.3
mass = 0.7
com = [-0.15, 0.02, 0.0]
inertia = {{ xx = 0.001, yy = 0.002, zz = 0.002 }}
"""


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """The hostile arm derived and compiled, from inside its own folder (where a payload would write)."""
    root = tmp_path_factory.mktemp("hostile")
    (root / "arm.toml").write_text(HOSTILE_ARM, encoding="utf-8")
    cwd = os.getcwd()
    os.chdir(root)
    try:
        assert main(["derive", "arm.toml", "--out", "out", "--quiet"]) == 0
        arm = load(root / "out")
    finally:
        os.chdir(cwd)
    return root, arm


def test_the_title_and_docs_round_trip_exactly_and_run_nothing(hostile):
    root, arm = hostile
    assert arm.model.title == TITLE
    assert arm.model.param_docs == DOCS
    assert arm.compiled  # the C glue, with the title in a string literal, compiled
    assert TITLE in arm.model.fast.__doc__
    assert not list(root.rglob("PWNED")) and not Path("PWNED").exists()
    assert arm.inverse_dynamics([0.1, 0.2], [0.3, 0.4], [0.5, 0.6]).shape == (2,)


def test_the_generated_python_holds_the_text_only_as_literals(hostile):
    """Every line of the generated modules that holds user text is a docstring line or a string literal."""
    import ast

    root, _ = hostile
    for module in ("hostile_numpy.py", "hostile_casadi.py"):
        tree = ast.parse((root / "out" / module).read_text())
        assert ast.get_docstring(tree).startswith(("NumPy functions of the ", "CasADi Functions of the "))
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "__import__"]
        assert not calls, module


def test_the_exports_are_well_formed_xml_with_the_title_in_a_comment(hostile):
    _, arm = hostile
    for text in (export_urdf(arm), export_mjcf(arm)):
        root = ET.fromstring(text.split("\n", 1)[1] if text.startswith("<?xml") else text)
        assert root.tag in ("robot", "mujoco")
        comment = re.search(r"<!--(.*?)-->", text, re.S).group(1)
        assert "--" not in comment and not comment.endswith("-")
        assert PAYLOAD.replace("--", "- -") in comment


def test_the_latex_document_compiles_with_the_text_escaped(hostile, tmp_path):
    pdflatex = require_tool("pdflatex", "apt-get install texlive-latex-base texlive-latex-recommended (make tools)")
    root, _ = hostile
    source = root / "out" / "latex" / "hostile_document.tex"
    run = subprocess.run(
        [pdflatex, "-interaction=nonstopmode", "-halt-on-error", "-output-directory", str(tmp_path), source.name],
        cwd=source.parent,  # the document inputs its equations from beside it
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout[-3000:]
    assert (tmp_path / "hostile_document.pdf").stat().st_size > 1000


def test_a_template_that_prints_user_text_raw_fails_the_derivation():
    env = environment()
    with pytest.raises(TemplateEscapeError, match="without escaping it"):
        env.from_string("TITLE = {{ t }}").render(t=UserText("x"))
    assert env.from_string("TITLE = {{ t | pyrepr }}").render(t=UserText('a"b')) == "TITLE = 'a\"b'"
    assert env.from_string("{{ t | c_string }}").render(t=UserText('\\"??/é')) == '\\\\\\"\\?\\?/\\303\\251'


# ----------------------------------------------------------------------------------------------------- names
def _arm_with_symbol(symbol: str, model: str = "hostile") -> dict:
    return {
        "name": model,
        "joint": [
            {
                "a": {"symbol": symbol, "value": 0.5},
                "mass": 1.0,
                "com": [-0.2, 0.0, 0.0],
                "inertia": {"xx": 0.005, "yy": 0.006, "zz": 0.01},
            }
        ],
    }


def _hostile_names() -> list[str]:
    words, prefixes, suffixes = names.template_vocabulary()
    pool = set(words) | set(names.C_KEYWORDS) | set(names.C_LIBRARY) | set(keyword.kwlist) | names.RUNTIME
    pool |= {p + "x" for p in prefixes} | {"x" + s for s in suffixes} | {"y" + s for s in suffixes}
    pool |= {"q1", "dq3", "ddq2", "tau1", "x12", "tr0", "tr0_buf", "out_buf", "k", "np", "ca", "math"}
    return sorted(n for n in pool if re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,31}", n))


def test_every_name_the_templates_and_languages_reserve_is_refused():
    refused = []
    for name in _hostile_names():
        with pytest.raises(DescriptionError, match=f"symbol '{name}' is") as info:
            parse_description(_arm_with_symbol(name))
        refused.append(info.value)
    assert len(refused) > 300  # the templates alone hold hundreds of names


def test_a_name_built_from_the_models_own_name_is_refused():
    """``H_CHUNK`` for an arm named ``h`` (a macro of its C); ``h_fk`` (a C function)."""
    for name in ("H_CHUNK", "h_fk", "H_N_JOINTS"):
        with pytest.raises(DescriptionError, match=f"symbol '{name}'"):
            parse_description(_arm_with_symbol(name, model="h"))


def test_every_identifier_of_the_shipped_generated_code_is_reserved_but_the_models_own_parameters():
    """Read the generated C and Python of every shipped model: each name in it is one a user may not take."""
    from twor_sym.backends import numpy_module

    missed: dict[str, set[str]] = {}
    for model in ("twor", "threer", "puma560", "stanford", "panda"):
        own = set(numpy_module(model).PARAM_NAMES)
        text = ""
        files = [REPO / "generated" / f"{model}{suffix}" for suffix in (".h", "_glue.c", "_numpy.py", "_casadi.py")]
        files += sorted((REPO / "generated").glob(f"{model}_part*.c")) + sorted(
            (REPO / "generated").glob(f"{model}_packed*.c")
        )
        assert len(files) >= 6
        for path in files:
            source = path.read_text()
            source = re.sub(r'"""[\s\S]*?"""|//[^\n]*|#[^\n]*|"(?:[^"\\\n]|\\.)*"', " ", source)
            source = re.sub(r"\b(np|ca|math)\.[A-Za-z_][A-Za-z0-9_]*", " ", source)  # attributes shadow nothing
            text += source
        found = set(re.findall(r"\b[A-Za-z][A-Za-z0-9_]*\b", text)) - own
        missed[model] = {n for n in found if names.reserved_reason(n, model) is None}
    assert missed == {m: set() for m in missed}


def test_allowed_unusual_names_derive_compile_and_identify(tmp_path):
    """Names that are none of the above (``k_spring``, ``Mass2``, ``link_len``) work through identification."""
    text = (
        (REPO / "tests" / "test_output_safety.py")
        .read_text()
        .split('ARM = """', 1)[1]
        .split('"""', 1)[0]
        .replace('symbol = "m1"', 'symbol = "Mass2"')
        .replace("a = 0.4", 'a = { symbol = "link_len", value = 0.4 }')
        .replace("mass = 0.7", 'mass = { symbol = "k_spring", value = 0.7 }')
    )
    (tmp_path / "arm.toml").write_text(text)
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    arm = load(tmp_path / "out")
    assert arm.compiled and set(arm.named_params()) == {"Mass2", "link_len", "k_spring"}
    base = arm.base_parameters()
    assert base.shape == (len(arm.model.numpy.BASE_PARAMETER_NAMES),)


def test_a_parameter_named_like_a_generated_function_is_refused_in_one_line(tmp_path, capsys):
    text = HOSTILE_ARM.replace('symbol = "l1"', 'symbol = "mass_matrix"')
    (tmp_path / "arm.toml").write_text(text, encoding="utf-8")
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "out")]) == 2
    lines = error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "'mass_matrix'" in lines[0] and not (tmp_path / "out").exists()


def test_a_failed_compilation_fails_the_command_and_writes_nothing(tmp_path, capsys, monkeypatch):
    import twor_sym._compile as compile_module

    monkeypatch.setattr(compile_module, "build_extension", lambda *args: (None, "x.c:3:1: error: boom\nmore\n"))
    (tmp_path / "arm.toml").write_text(HOSTILE_ARM, encoding="utf-8")
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "internal error" in err and "x.c:3:1: error: boom" in err and "nothing was written" in err
    assert not (tmp_path / "out").exists()
    log = re.search(r"whole log: (\S+)\)", err).group(1)
    assert Path(log).read_text() == "x.c:3:1: error: boom\nmore\n"
    os.unlink(log)
