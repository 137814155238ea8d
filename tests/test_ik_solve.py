"""The closed form of a spherical-wrist arm as a program of subproblems (derive/ik_solve.py), run numerically.

The program is evaluated step by step (each step lambdified here) and checked with forward kinematics written
apart from it: the PUMA 560's runtime ``pose``, and for random arms of the family (random lengths and offsets,
both D-H conventions) this test's own D-H product. Every valid branch reaches the pose; the joint values that made
the pose are one of the branches; a generic pose has eight distinct solutions; a pose out of reach has none.
"""

import numpy as np
import pytest
import sympy as sp
from reference import dh_link

from derive.description import parse_description
from derive.ik_solve import spherical_wrist_solution, target_symbols
from derive.shipped import shipped_models
from twor_sym import models
from twor_sym.errors import InvalidArgumentError


def _runner(solution):
    rotation, position = target_symbols()
    inputs = list(rotation) + list(position)
    steps = []
    for symbol, expr in solution.steps:
        deps = sorted(expr.free_symbols, key=str)
        steps.append((symbol, sp.lambdify(deps, expr, "math"), deps))

    def run(pose):
        env = dict(zip(inputs, [*pose[:3, :3].ravel(), *pose[:3, 3]]))
        for symbol, f, deps in steps:
            env[symbol] = f(*[env[d] for d in deps])
        return [(b.name, np.array([env[s] for s in b.q]), env[b.validity]) for b in solution.branches]

    return run


def _wrapped(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def _check(run, fk, q):
    """Every valid branch reaches fk(q); q is one of them; the distinct valid solutions, counted."""
    pose = fk(q)
    found, distinct = np.inf, []
    for _, qs, validity in run(pose):
        if validity < 0:
            continue
        assert np.abs(fk(qs) - pose).max() <= 1e-10 * max(1.0, np.abs(pose).max())
        found = min(found, float(np.abs(_wrapped(qs - q)).max()))
        if all(np.abs(_wrapped(qs - other)).max() > 1e-6 for other in distinct):
            distinct.append(qs)
    assert found <= 1e-9
    return len(distinct)


def test_the_puma_560_reaches_every_pose_on_eight_branches():
    model = next(m for m in shipped_models() if m.name == "puma560")
    solution = spherical_wrist_solution(model)
    assert len(solution.branches) == 8 and len({b.name for b in solution.branches}) == 8
    run, puma = _runner(solution), models.puma560()
    rng = np.random.default_rng(560)
    lo, hi = (np.clip(v, -np.pi, np.pi) for v in np.array(puma.joint_limits).T)
    counts = [_check(run, puma.pose, rng.uniform(lo, hi)) for _ in range(200)]
    assert np.mean(np.array(counts) == 8) > 0.95  # generic poses: eight postures (singular ones fewer)
    # a pose out of reach: its wrist centre 2 m from the shoulder; no branch is valid
    far = puma.pose(np.zeros(6))
    far[:3, 3] = [2.0, 0.0, 0.67183]
    assert all(validity < 0 for _, _, validity in run(far))


@pytest.mark.parametrize("modified", [False, True])
def test_random_arms_of_the_family(modified):
    rng = np.random.default_rng(7 + modified)
    twists = [0, 90, 0, -90, 90, -90] if modified else [90, 0, -90, 90, -90, 0]
    for k in range(6):
        lengths = np.round(rng.uniform(0.1, 0.6, 6), 3)
        if modified:  # a_{i-1}: zero before joints 1, 2 (the shoulder) and 5, 6 (the wrist)
            rows = [(0.0, twists[0], lengths[0]), (0.0, twists[1], lengths[1]), (lengths[2], 0, lengths[3])]
            rows += [(lengths[4], twists[3], lengths[5]), (0.0, twists[4], 0.0), (0.0, twists[5], 0.1)]
        else:
            rows = [(0.0, 90, lengths[0]), (lengths[1], 0, lengths[2]), (lengths[3], -90, lengths[4])]
            rows += [(0.0, 90, lengths[5]), (0.0, -90, 0.0), (0.0, 0, 0.1)]
        model = parse_description(
            {
                "name": f"arm{k}",
                "convention": "modified" if modified else "standard",
                "joint": [
                    {
                        "a": float(a),
                        "alpha": {"deg": alpha},
                        "d": float(d),
                        "mass": 1.0,
                        "com": [0.0, 0.0, 0.0],
                        "inertia": {"xx": 0.01, "yy": 0.01, "zz": 0.01},
                    }
                    for a, alpha, d in rows
                ],
            }
        )

        def fk(q, rows=rows):
            pose = np.eye(4)
            for (a, alpha, d), theta in zip(rows, q):
                pose = pose @ dh_link(a, np.radians(alpha), d, theta, modified)
            return pose

        run = _runner(spherical_wrist_solution(model))
        counts = [_check(run, fk, q) for q in rng.uniform(-np.pi, np.pi, (20, 6))]
        assert max(counts) == 8


@pytest.mark.parametrize("name", ["twor", "stanford", "panda"])
def test_other_families_are_refused_by_name(name):
    model = next(m for m in shipped_models() if m.name == name)
    with pytest.raises(InvalidArgumentError, match=f"{name} is not a 6R arm with a spherical wrist at the end"):
        spherical_wrist_solution(model)
