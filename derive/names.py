"""The names a user's parameter symbol may not take: every identifier the generated code uses for itself.

A parameter symbol becomes a variable in the generated NumPy, CasADi and C code (``l2 = params[..., 3]``,
``const double l2 = params[3];``), so it must not be a keyword, a builtin, a C library name, or any name the
templates or the printers write themselves. The templates' names are read from the templates (``derive/templates``)
when the derivation runs, not listed by hand, so a name added to a template is reserved at once:

* every identifier in a template's literal text (``out_buf``, ``count``, ``k``, ``PyArray_DATA``, ...);
* every prefix and suffix that a template glues to a generated name (``py_{{ name }}`` reserves names starting
  with ``py_``; ``{{ arg.name }}_a`` those ending in ``_a``; ``{{ model | upper }}_CHUNK`` those ending in
  ``_CHUNK``);
* the names of the generated functions, inputs and outputs (``mass_matrix``, ``J``), read from ``functions.py``;
* the names the printers and the derivation generate: joint variables ``q1``, temporaries ``x12``, hoisted
  sines ``tr3``, and the model's own prefix (``{model}_...``).

Only the standard library is used.
"""

from __future__ import annotations

import ast
import builtins
import functools
import keyword
import re
from pathlib import Path

TEMPLATES = Path(__file__).parent / "templates"
FUNCTIONS = Path(__file__).parent / "functions.py"

# The patterns of names the derivation and the printers generate (joint variables, temporaries, hoisted sines
# and their buffers), and the modules the generated Python imports.
GENERATED = re.compile(r"^((q|dq|ddq|tau|x|y|z|t|tr|s|c|p|v|w|f|n|u)\d*(_\w*)?|np|ca|math|cmath|pi|e|E|I|inf|nan)$")

# C99/C11 keywords, and the names of the C library and Python's C API that the generated C can see (the headers
# it includes: math.h, stddef.h, string.h, Python.h, numpy/arrayobject.h).
C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern float for goto if inline int long
    register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while
    _Alignas _Alignof _Atomic _Bool _Complex _Generic _Imaginary _Noreturn _Static_assert _Thread_local
    bool true false asm typeof""".split()
)
C_LIBRARY = frozenset(
    """size_t ssize_t ptrdiff_t intptr_t uintptr_t int8_t int16_t int32_t int64_t uint8_t uint16_t uint32_t uint64_t
    NULL INFINITY NAN HUGE_VAL HUGE_VALF HUGE_VALL FLT_MAX DBL_MAX DBL_EPSILON DBL_MIN M_PI M_E errno EOF
    offsetof assert abort exit malloc calloc realloc free memcpy memmove memset memcmp strcmp strlen strncmp
    printf fprintf sprintf snprintf stdin stdout stderr
    sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp exp2 expm1 log log2 log10 log1p logb
    pow sqrt cbrt hypot fabs floor ceil round lround llround trunc rint lrint nearbyint fmod remainder remquo
    copysign nan fdim fmax fmin fma frexp ldexp modf scalbn scalbln ilogb erf erfc tgamma lgamma signbit isnan
    isinf isfinite isnormal fpclassify sincos
    sinf cosf tanf sqrtf fabsf powf expf logf atan2f sinl cosl tanl sqrtl fabsl powl expl logl atan2l""".split()
)
# Arguments of the runtime's constructors and methods that take a model's parameters as keywords
# (``SerialArm(model, **params)``, ``arm.with_params(**params)``).
RUNTIME = frozenset({"self", "cls", "model", "params", "args", "kwargs"})

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_JINJA = re.compile(r"\{\{.*?\}\}|\{%.*?%\}|\{#.*?#\}", re.S)


@functools.cache
def template_vocabulary() -> tuple[frozenset[str], frozenset[str], frozenset[str]]:
    """(identifiers, prefixes, suffixes) read from the literal text of every template."""
    words: set[str] = set()
    prefixes: set[str] = set()
    suffixes: set[str] = set()
    for path in sorted(TEMPLATES.glob("*.jinja")):
        if ".tex." in path.name:
            continue  # LaTeX is no code: a symbol there is math, printed by SymPy
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"([A-Za-z_][A-Za-z0-9_]*_)\{\{", text):
            prefixes.add(m.group(1))
        for m in re.finditer(r"\}\}(_[A-Za-z0-9_]+)", text):
            suffixes.add(m.group(1))
        literal = _JINJA.sub(" ", text)
        # comments, docstrings and string literals are prose, not names the code declares
        literal = re.sub(r'"""[\s\S]*?"""', " ", literal)
        literal = re.sub(r"//[^\n]*|^\s*#(?!include|define|if|endif|else|pragma|undef)[^\n]*", " ", literal, flags=re.M)
        literal = re.sub(r'"(?:[^"\\\n]|\\.)*"', " ", literal)
        words.update(_IDENT.findall(literal))
    # a lone "_" is no affix
    return frozenset(words), frozenset(prefixes), frozenset(s for s in suffixes if s != "_")


@functools.cache
def function_vocabulary() -> tuple[frozenset[str], frozenset[str]]:
    """(names, prefixes) of the generated functions, their inputs and outputs, read from ``functions.py``.

    Read from its syntax tree: every string constant that is an identifier (``"mass_matrix"``, ``"J"``), and the
    literal start of every f-string that builds one (``f"ik_elbow_{elbow}"``), so a function added there is
    reserved at once.
    """
    tree = ast.parse(FUNCTIONS.read_text(encoding="utf-8"))
    words = set()
    prefixes = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr) and node.values and isinstance(node.values[0], ast.Constant):
            head = str(node.values[0].value)
            if head.isidentifier():
                prefixes.add(head)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.isidentifier():
            words.add(node.value)
    return frozenset(words), frozenset(prefixes)


def reserved_reason(name: str, model: str) -> str | None:
    """Why the generated code of the model ``model`` cannot hold a parameter called ``name``, or ``None``."""
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return "a Python keyword"
    if name in dir(builtins):
        return "a Python builtin"
    if name in C_KEYWORDS:
        return "a C keyword"
    if name in C_LIBRARY:
        return "a name of the C library"
    if name in RUNTIME:
        return "an argument name of the runtime"
    if GENERATED.match(name):
        return "a name the derivation generates (joint variables, temporaries, modules)"
    if name.startswith(("Py", "PY", "NPY", "npy", "_")):
        return "a prefix of Python's and NumPy's C API"
    if name == model or name.startswith((f"{model}_", f"{model.upper()}_")):
        return f"the model's own name or prefix ({model}_...)"
    function_words, function_prefixes = function_vocabulary()
    if name in function_words or name.startswith(tuple(sorted(function_prefixes))):
        return "the name of a generated function, or of one of their inputs or outputs"
    words, prefixes, suffixes = template_vocabulary()
    if name in words:
        return "an identifier the code templates use"
    for prefix in sorted(prefixes):
        if name.startswith(prefix):
            return f"a name starting with {prefix!r}, which the code templates generate"
    for suffix in sorted(suffixes):
        if name.endswith(suffix):
            return f"a name ending in {suffix!r}, which the code templates generate"
    return None
