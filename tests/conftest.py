import os
import shutil
import sys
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


@pytest.fixture
def paper_arm() -> TwoR:
    return TwoR()
