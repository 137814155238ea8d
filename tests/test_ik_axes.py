"""The inverse-kinematics family of an arm, read off its joint axes exactly (derive/ik_axes.py).

Each family is checked against what is known of the arm (the PUMA 560's and the Stanford arm's spherical wrists,
the UR5's three parallel axes, the Panda's shoulder) and, for random D-H tables of exact numbers in both
conventions, against a numeric test of the geometry at random joint values, written here (its own D-H
transforms, closest points of lines): what the family claims must hold at every configuration.
"""

import numpy as np
import pytest
import sympy as sp
from reference import dh_link

from derive.description import parse_description
from derive.ik_axes import classify, is_zero
from derive.shipped import shipped_models

# The UR5 from Universal Robots' published D-H parameters (standard convention, m, rad).
UR5_DH = [
    (0.0, 90, 0.089159),
    (-0.425, 0, 0.0),
    (-0.39225, 0, 0.0),
    (0.0, 90, 0.10915),
    (0.0, -90, 0.09465),
    (0.0, 0, 0.0823),
]


def _description(name, rows, convention="standard", joints=None):
    """A description table of a D-H arm with unit masses (the geometry is what is tested)."""
    joints = joints or ["revolute"] * len(rows)
    return parse_description(
        {
            "name": name,
            "convention": convention,
            "joint": [
                {
                    "a": a,
                    "alpha": {"deg": alpha},
                    "d": d,
                    "type": kind,
                    "mass": 1.0,
                    "com": [0.0, 0.0, 0.0],
                    "inertia": {"xx": 0.01, "yy": 0.01, "zz": 0.01},
                }
                for (a, alpha, d), kind in zip(rows, joints)
            ],
        }
    )


@pytest.mark.parametrize(
    ("name", "family", "joints", "parameter"),
    [
        ("twor", "planar", (1, 2), None),
        ("threer", "planar", (1, 2, 3), None),
        ("puma560", "spherical wrist", (4, 5, 6), None),
        ("stanford", "spherical wrist", (4, 5, 6), None),
        ("panda", "one joint as parameter, then spherical wrist", (1, 2, 3), 7),
    ],
)
def test_the_shipped_arms_families(name, family, joints, parameter):
    model = next(m for m in shipped_models() if m.name == name)
    geometry = classify(model)
    assert (geometry.family, geometry.joints, geometry.parameter) == (family, joints, parameter)
    if name == "puma560":  # its shoulder and elbow axes are parallel, its wrist centre 0.4318 m above the elbow
        assert geometry.relations[1] == "parallel"
        assert geometry.relations[3:] == ("intersecting", "intersecting")
        assert geometry.meeting[3] == geometry.meeting[4]


def test_the_ur5_has_three_parallel_axes_and_not_a_spherical_wrist():
    geometry = classify(_description("ur5", UR5_DH))
    assert (geometry.family, geometry.joints) == ("three parallel", (2, 3, 4))
    assert geometry.relations == ("intersecting", "parallel", "parallel", "intersecting", "intersecting")
    # its wrist axes meet pairwise, at two different points (d5 between them): no spherical wrist
    assert geometry.meeting[3] != geometry.meeting[4]
    assert geometry.describe() == "three parallel (joints 2-3-4)"


def test_a_symbolic_parameter_counts_for_every_value_of_it():
    """A wrist offset that is a symbol (default 0) is not zero for every value: no spherical wrist; the same arm
    with the offset 0 has one."""
    rows = [(0.0, 90, 0.5), (0.4, 0, 0.0), (0.0, 90, 0.0), (0.0, -90, 0.4), (0.0, 90, 0.0), (0.0, 0, 0.1)]
    exact = classify(_description("wrist", rows))
    assert (exact.family, exact.joints) == ("spherical wrist", (4, 5, 6))
    data = {
        "name": "offset",
        "joint": [
            {
                "a": a if k != 4 else {"symbol": "a5", "value": 0.0},
                "alpha": {"deg": alpha},
                "d": d,
                "mass": 1.0,
                "com": [0.0, 0.0, 0.0],
                "inertia": {"xx": 0.01, "yy": 0.01, "zz": 0.01},
            }
            for k, (a, alpha, d) in enumerate(rows)
        ],
    }
    symbolic = classify(parse_description(data))
    assert symbolic.family == "none" and symbolic.relations[4] == "skew"


def test_floats_are_compared_on_their_scale():
    x = sp.Float(0.1) + sp.Float(0.2) - sp.Float(0.3)  # 5.6e-17
    assert is_zero(x) and not is_zero(sp.Float(1e-6)) and not is_zero(sp.Symbol("a"))
    assert is_zero(sp.cos(sp.pi / 2)) and not is_zero(sp.cos(sp.Float(1.5708)))


def _axes(rows, q, modified):
    """Each joint's axis (point, direction) at the joint values ``q``, by this test's own D-H product."""
    frames, current = [np.eye(4)], np.eye(4)
    for (a, alpha, d), theta in zip(rows, q):
        current = current @ dh_link(a, np.radians(alpha), d, theta, modified)
        frames.append(current)
    chosen = frames[1:] if modified else frames[:-1]
    return [(f[:3, 3], f[:3, 2]) for f in chosen]


def _meet(first, second):
    """The closest points of two lines and their distance (inf when parallel)."""
    (p, u), (r, v) = first, second
    w = np.cross(u, v)
    if np.linalg.norm(w) < 1e-9:
        return None, np.inf
    s = np.dot(np.cross(r - p, v), w) / np.dot(w, w)
    t = np.dot(np.cross(r - p, u), w) / np.dot(w, w)
    return (p + s * u + r + t * v) / 2, float(np.linalg.norm(p + s * u - r - t * v))


@pytest.mark.parametrize("modified", [False, True])
def test_random_exact_arms_against_their_geometry_at_random_joint_values(modified):
    rng = np.random.default_rng(12 + modified)
    seen = set()
    for k in range(60):
        rows = []
        for _ in range(6):
            alpha = int(rng.choice([0, 90, -90, 180]))
            a = 0.0 if rng.random() < 0.5 else round(float(rng.uniform(-0.5, 0.5)), 3)
            d = 0.0 if rng.random() < 0.5 else round(float(rng.uniform(-0.5, 0.5)), 3)
            rows.append((a, alpha, d))
        if k % 3 == 0:  # a spherical wrist built in: no offsets, twists of 90 degrees, at the end
            rows[3:] = [(0.0, 90, rows[3][2]), (0.0, -90, 0.0), (0.0, 0, rows[5][2])]
        if k % 3 == 1:  # three parallel axes built in
            rows[1] = (rows[1][0], 0, rows[1][2])
            rows[2] = (rows[2][0], 0, rows[2][2])
        geometry = classify(_description(f"arm{k}", rows, "modified" if modified else "standard"))
        seen.add(geometry.family)
        for q in rng.uniform(-np.pi, np.pi, (5, 6)):
            axes = _axes(rows, q, modified)
            for i, relation in enumerate(geometry.relations):  # each consecutive pair, at every q
                point, distance = _meet(axes[i], axes[i + 1])
                if relation == "parallel":
                    assert distance == np.inf
                elif relation == "intersecting":
                    assert distance < 1e-9
                else:
                    assert 1e-9 < distance < np.inf
            if geometry.family == "spherical wrist":
                first, second, third = (j - 1 for j in geometry.joints)
                p, _ = _meet(axes[first], axes[second])
                r, _ = _meet(axes[second], axes[third])
                assert np.linalg.norm(p - r) < 1e-9  # one point, at every q
            if geometry.family == "three parallel":
                first = geometry.joints[0] - 1
                for j in (first + 1, first + 2):
                    assert np.linalg.norm(np.cross(axes[first][1], axes[j][1])) < 1e-12
    assert {"spherical wrist", "three parallel", "none"} <= seen
