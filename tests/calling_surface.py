"""The calling surface, exhaustively: every method of every shipped arm, on the compiled and the NumPy path.

Run as a child process by ``test_calling_surface.py`` (so that a crash fails the test instead of killing the
run); prints one JSON line with the counts. For each method it tries arrays of every dtype, byte order,
alignment, memory order and stride, every dimension count from 0 to 64, broadcasting combinations, NaN and
infinity in each input of batches longer than one processing block (alone, and with every input of the same
batch shape, as the compiled path takes them: a short batch and one past the first block), and positional,
keyword, too few and too many arguments; and that each result is a fresh array the caller owns (it can be
resized). Each case must give, on both paths, the reference result (the NumPy path on a clean float64 copy of
the same numbers, to 1e-12) or the same error (type and message), which must be a ``TypeError`` or a
``ValueError`` subclass.
"""

from __future__ import annotations

import json
import pickle
import sys
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from conftest import numpy_only

from twor_sym import models
from twor_sym.arm import METHODS

BLOCK = 2048  # the compiled path checks and computes batches in blocks of this many samples


def variants(n: int, rng: np.random.Generator) -> list[tuple[str, Any, Any]]:
    """(label, value as passed, the same numbers as a clean float64 array or None when invalid)."""
    base = rng.uniform(-1.0, 1.0, (3, n))
    out: list[tuple[str, Any, Any]] = []
    for dtype in ("<f8", ">f8", "<f4", ">f4", "<i8", ">i4", "u1", "i2"):
        v = (base * 3).astype(dtype) if dtype[-2] in "iu" else base.astype(dtype)
        out.append((f"dtype {dtype}", v, v.astype(np.float64)))
    out.append(("bool", base > 0, (base > 0).astype(np.float64)))
    out.append(("list", base.tolist(), base))
    out.append(("tuple row", tuple(base[0]), base[0]))
    out.append(("complex", base.astype(complex), None))
    out.append(("object", base.astype(object), None))
    out.append(("string", "q", None))
    out.append(("None", None, None))
    raw = np.zeros(base.size * 8 + 1, dtype=np.uint8)
    unaligned = np.frombuffer(raw.data, dtype=np.float64, count=base.size, offset=1).reshape(base.shape)
    unaligned[...] = base
    out.append(("unaligned", unaligned, base.copy()))
    out.append(("fortran", np.asfortranarray(base), base.copy()))
    wide = np.repeat(base, 2, axis=0)
    out.append(("stride 2", wide[::2], wide[::2].copy()))
    out.append(("negative stride", base[::-1], base[::-1].copy()))
    out.append(("column view", np.ascontiguousarray(base.T).T, base.copy()))
    readonly = base.copy()
    readonly.setflags(write=False)
    out.append(("read-only", readonly, base.copy()))
    out.append(("subclass", base.view(np.matrix) if base.ndim == 2 else base, base.copy()))
    for k in (0, 1, 2, 24, 25, 26, 32, 33, 62, 63, 64):
        shape = (n,) if k == 1 else ((1,) * (k - 1) + (n,) if k > 0 else ())
        value = np.full(shape, 0.25) if k > 0 else np.float64(0.25)
        valid = 1 <= k <= 25
        out.append((f"{k} dims", value, value.astype(np.float64) if valid else None))
    out.append(("wrong width", np.zeros((3, n + 1)), None))
    out.append(("empty batch", np.zeros((0, n)), np.zeros((0, n))))
    out.append(("ragged", [[0.0] * n, [0.0] * (n - 1)], None))
    for bad in (np.nan, np.inf, -np.inf):
        long = rng.uniform(-1.0, 1.0, (BLOCK + 500, n))
        long[BLOCK + 100, n - 1] = bad
        out.append((f"{bad} after one block", long, None))
        single = base[0].copy()
        single[0] = bad
        out.append((f"{bad} single", single, None))
    return out


def outcome(fn: Callable[[], Any]) -> tuple[str, Any]:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return "value", np.asarray(fn(), dtype=np.float64)
    except (TypeError, ValueError) as exc:
        return "error", (type(exc).__name__, str(exc))
    except Exception as exc:  # noqa: BLE001 - any other exception is what the test counts as a traceback
        return "traceback", (type(exc).__name__, str(exc))


def same(a: tuple[str, Any], b: tuple[str, Any]) -> bool:
    if a[0] != b[0]:
        return False
    if a[0] == "value":
        x, y = a[1], b[1]
        scale = max(1.0, float(np.abs(y).max())) if y.size else 1.0
        return bool(x.shape == y.shape and (x.size == 0 or np.abs(x - y).max() <= 1e-12 * scale))
    return bool(a[1] == b[1])


def run() -> dict[str, Any]:
    rng = np.random.default_rng(99)
    counts = {"cases": 0, "wrong": 0, "tracebacks": 0, "mismatches": 0}
    problems: list[str] = []
    for name in models.SHIPPED:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fast = models.by_name(name)
        slow = numpy_only(fast)
        n = fast.n
        pool = variants(n, rng)
        for method in METHODS:
            if method not in fast.model.functions:
                continue
            inputs = fast.model.function_inputs[method][:-1]
            others = [rng.uniform(-1.0, 1.0, (3, n)) for _ in inputs]
            cases: list[tuple[str, tuple[Any, ...], dict[str, Any], Any]] = []
            for k in range(len(inputs)):
                for label, value, clean in pool:
                    args = list(others)
                    args[k] = value
                    ref_args = list(others)
                    ref_args[k] = clean
                    cases.append((f"{inputs[k]} {label}", tuple(args), {}, None if clean is None else ref_args))
            # a bad value in each input in turn, every input of the same batch shape (the compiled path's own
            # case): a short batch, and one longer than a block with the bad value past the first block
            for rows, at in ((3, 1), (BLOCK + 500, BLOCK + 100)):
                for bad in (np.nan, np.inf):
                    for k in range(len(inputs)):
                        batch = [rng.uniform(-1.0, 1.0, (rows, n)) for _ in inputs]
                        batch[k][at, n - 1] = bad
                        cases.append((f"{inputs[k]} {bad} at row {at} of {rows}, same shapes", tuple(batch), {}, None))
            cases.append(("keywords", (), dict(zip(inputs, others)), list(others)))
            cases.append(("too few", tuple(others[:-1]), {}, None))
            cases.append(("too many", (*others, others[0]), {}, None))
            cases.append(
                ("broadcast", tuple(o[:1] for o in others[:1]) + tuple(others[1:]), {}, [others[0][:1], *others[1:]])
            )
            if len(inputs) > 1:
                cases.append(("no broadcast", (others[0][:2], *others[1:]), {}, None))
            for label, args, kwargs, ref_args in cases:
                counts["cases"] += 1
                on_fast, on_slow = getattr(fast, method), getattr(slow, method)
                got_fast = outcome(lambda f=on_fast, a=args, kw=kwargs: f(*a, **kw))
                got_slow = outcome(lambda f=on_slow, a=args, kw=kwargs: f(*a, **kw))
                where = f"{name}.{method}({label})"
                if "traceback" in (got_fast[0], got_slow[0]):
                    counts["tracebacks"] += 1
                    problems.append(f"{where}: {got_fast} / {got_slow}")
                    continue
                if not same(got_fast, got_slow):
                    counts["mismatches"] += 1
                    fast_text, slow_text = str(got_fast[1])[:120], str(got_slow[1])[:120]
                    problems.append(f"{where}: compiled {got_fast[0]} {fast_text} vs numpy {got_slow[0]} {slow_text}")
                    continue
                if ref_args is not None:
                    clean = [np.asarray(a, dtype=np.float64) for a in ref_args]
                    reference, params = getattr(slow.model.numpy, method), slow.params
                    expected = outcome(lambda f=reference, c=clean, p=params: f(*c, p))
                    if expected[0] == "value" and not same(got_fast, expected):
                        counts["wrong"] += 1
                        problems.append(f"{where}: {got_fast[0]} {str(got_fast[1])[:120]} (expected a value)")
                    elif expected[0] != "value" and got_fast[0] != "error":
                        counts["wrong"] += 1
                        problems.append(f"{where}: accepted inputs that do not broadcast")
                elif got_fast[0] != "error":
                    counts["wrong"] += 1
                    problems.append(f"{where}: accepted an invalid input")
        # the methods pickle and keep their documented signatures
        for method in METHODS:
            if method in fast.model.functions:
                counts["cases"] += 1
                bound = getattr(fast, method)
                again = pickle.loads(pickle.dumps(bound))
                probe = rng.uniform(-1.0, 1.0, n)
                args = [probe] * (len(fast.model.function_inputs[method]) - 1)
                if not same(outcome(lambda b=again, a=args: b(*a)), outcome(lambda b=bound, a=args: b(*a))):
                    counts["wrong"] += 1
                    problems.append(f"{name}.{method}: pickled method differs")
                # a result is indistinguishable from a fresh array: the caller owns it and may resize it
                for path, arm in (("compiled", fast), ("numpy", slow)):
                    counts["cases"] += 1
                    result = getattr(arm, method)(*args)
                    if not isinstance(result, np.ndarray) or result.ndim == 0:
                        continue
                    try:
                        if not (result.flags.owndata and sys.getrefcount(result) == 2):
                            raise ValueError(f"owndata {result.flags.owndata}, {sys.getrefcount(result)} references")
                        result.resize(result.size + 1, refcheck=True)
                    except ValueError as exc:
                        counts["wrong"] += 1
                        problems.append(f"{name}.{method} on the {path} path: not a fresh array ({exc})")
    return {**counts, "problems": problems[:40]}


if __name__ == "__main__":
    print(json.dumps(run()))
    sys.exit(0)
