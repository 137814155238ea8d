"""The benchmark's paths compute the same numbers before anything is timed (benchmarks/run.py)."""

import numpy as np

from benchmarks.run import build_paths, check_paths
from twor_sym import TwoR


def test_every_benchmarked_path_agrees():
    arm = TwoR(l1=1.0, l2=0.8, m1=16.92, m2=12.0, lc1=0.48, lc2=0.4, I1=1.37887, I2=0.7, g=9.81)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, dq, x = rng.uniform(-2, 2, (3, 2))
        check_paths(build_paths(arm), (q, dq, x, arm.fk(rng.uniform(-2, 2, 2))))
