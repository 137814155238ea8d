import os
import re
import shutil
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))  # derive/ is used from the source tree, never installed

from twor_sym import TwoR  # noqa: E402


def require_tool(name: str, how: str) -> str:
    """The path of the system tool ``name``; else skip saying ``how`` to get it (under CI=true, fail instead)."""
    path = shutil.which(name)
    if path is None:
        message = f"{name} is not installed: {how}"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"{message} (CI=true: a missing tool is a failure, not a skip)")
        pytest.skip(message)
    return path


def numpy_only(arm):
    """The same arm on the NumPy path, as a machine without a compiler runs it (no compiled extension)."""
    from twor_sym.arm import SerialArm
    from twor_sym.backends import GeneratedModel

    m = arm.model
    return SerialArm(GeneratedModel(m.numpy, lambda: m.casadi, None, m.directory), **arm.named_params())


def random_parameters(rng: np.random.Generator) -> dict:
    """A random but physical 2-R parameter set (SI)."""
    l1, l2 = rng.uniform(0.2, 2.0, size=2)
    return {
        "l1": l1,
        "l2": l2,
        "m1": rng.uniform(0.5, 20.0),
        "m2": rng.uniform(0.5, 20.0),
        "lc1": rng.uniform(0.05, 1.0) * l1,
        "lc2": rng.uniform(0.05, 1.0) * l2,
        "I1": rng.uniform(0.0, 2.0),
        "I2": rng.uniform(0.0, 2.0),
        "g": rng.uniform(0.0, 12.0),
    }


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


@contextmanager
def numpy_path() -> Iterator[None]:
    """Every shipped model on the NumPy path, as on a machine where the compiled extensions are not built.

    The extensions' imports fail (``None`` in ``sys.modules`` makes ``import`` raise ``ImportError``, as a missing
    ``.so`` does), so every arm made inside takes the path such a machine takes: the validated NumPy functions,
    and ``NotImplemented`` from the stand-in wherever the runtime asks the extension first (``simulate``'s inner
    loop among them). The warning that says so once per model is silenced here.
    """
    from twor_sym import backends, models

    with pytest.MonkeyPatch.context() as mp:
        for name in models.SHIPPED:
            mp.setitem(sys.modules, f"twor_sym._fast_{name}", None)
        mp.setattr(backends, "_FAST_WARNED", set(models.SHIPPED))
        backends.GeneratedModel.shipped.__func__.cache_clear()
        try:
            if TwoR().compiled or models.puma560().compiled:
                raise AssertionError("the NumPy path could not be forced: an arm still has its compiled extension")
            yield
        finally:
            backends.GeneratedModel.shipped.__func__.cache_clear()


@pytest.fixture(scope="module", params=["compiled", "numpy"])
def runtime_path(request: pytest.FixtureRequest) -> Iterator[str]:
    """Run the test on the compiled path and again on the NumPy path (every arm made inside it).

    Each runtime-level test module asks for it (``pytestmark = pytest.mark.usefixtures("runtime_path")``, or
    through ``paper_arm``), so that code reached only when the extension declines or is absent is tested too.
    """
    if request.param == "compiled":
        if not TwoR().compiled:
            message = "the compiled extension of twor is not built: run `make setup` (make test does it)"
            if os.environ.get("CI", "").lower() == "true":
                pytest.fail(f"{message} (CI=true: the compiled path must be tested)")
            pytest.skip(message)
        yield "compiled"
    else:
        with numpy_path():
            yield "numpy"


@pytest.fixture
def paper_arm(runtime_path: str) -> TwoR:
    """The paper's arm, on each path in turn."""
    arm = TwoR()
    assert arm.compiled == (runtime_path == "compiled")
    return arm


PROGRESS_LINE = re.compile(r"^twor-sym [a-z]+: \[ *[0-9.]+ s\] ")


def error_lines(err: str) -> list[str]:
    """The lines of a command's standard error that are not its progress lines (``[  1.2 s] ...``)."""
    return [line for line in err.splitlines() if not PROGRESS_LINE.match(line)]
