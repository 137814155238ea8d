"""Escaping for each language a user's text reaches in the generated files, and the guard that enforces it.

A user's text (``derive.model.UserText``: a description's title, a parameter's documentation) is printed by the
code templates only through the filter of the file's language; ``refuse_user_text`` is the Jinja2 ``finalize``
that stops a template printing it raw (``derive.codegen.environment``).
"""

from __future__ import annotations

from typing import Any

from derive.model import UserText


def refuse_user_text(value: Any) -> Any:
    """``value`` unchanged, unless it is a user's text printed raw: then a ``TemplateEscapeError``."""
    if isinstance(value, UserText):
        raise TemplateEscapeError(
            f"a template prints the user's text {str(value)[:40]!r} without escaping it; pass it through the "
            "filter of the file's language (pyrepr, pydoc, c_string, c_comment, tex)"
        )
    return value


class TemplateEscapeError(RuntimeError):
    """A template printed a user's text without the escaping of its language (a defect of the template)."""


def python_docstring_text(text: str) -> str:
    """Text for inside a Python docstring: backslashes, double quotes and non-ASCII escaped, on one line."""
    escaped = str(text).encode("unicode_escape").decode("ascii")
    return escaped.replace('"', '\\"')


def c_string_text(text: str) -> str:
    """Text for inside a C string literal: backslash, double quote and ``?`` (trigraphs) escaped; other bytes octal."""
    out = []
    for byte in str(text).encode("utf-8"):
        ch = chr(byte)
        if ch in '\\"?':
            out.append("\\" + ch)
        elif 0x20 <= byte < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return "".join(out)


def c_comment_text(text: str) -> str:
    """Text for a C ``//`` comment: printable ASCII without backslashes or question marks (no line splicing)."""
    return "".join(ch if (" " <= ch <= "~" and ch not in "\\?") else "_" for ch in str(text))


def tex_text(text: str) -> str:
    """Plain text (a title, a parameter's documentation) for a LaTeX document or comment.

    Its special characters escaped, ``^2`` raised, control characters as spaces, and characters that pdflatex
    cannot typeset in text (beyond ASCII and Latin-1 letters) written as their code point, ``[U+6F22]``.
    """
    special = {
        "\\": r"\textbackslash{}",
        "&": r"\&",
        "%": r"\%",
        "#": r"\#",
        "_": r"\_",
        "{": r"\{",
        "}": r"\}",
        "$": r"\$",
        "~": r"\textasciitilde{}",
        "^": r"\textasciicircum{}",
        "<": r"\textless{}",
        ">": r"\textgreater{}",
    }
    text = str(text)
    out = []
    k = 0
    while k < len(text):
        if text.startswith("^2", k):
            out.append(r"$^2$")
            k += 2
            continue
        ch = text[k]
        if ch in special:
            out.append(special[ch])
        elif not ch.isprintable():
            out.append(" ")
        elif ord(ch) < 0x80 or 0xC0 <= ord(ch) <= 0xFF:
            out.append(ch)  # ASCII, and the Latin-1 letters that LaTeX's UTF-8 input sets up in text
        else:
            out.append(f"[U+{ord(ch):04X}]")  # a character pdflatex has no glyph for: named, not dropped
        k += 1
    return "".join(out)
