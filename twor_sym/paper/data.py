"""The paper's data: its postures, positions, SolidWorks link, Table 2 and Section 5.8 as printed.

Printed values are kept as strings, so that their printed precision is known (``printed_tolerance``).
"""

from __future__ import annotations

POSTURES = ("elbow_up", "elbow_down")
HOME = (2.0, 0.0)
TARGET = (0.86, 1.5)
# The SolidWorks link of the paper's Figure 5: mass, centre of mass from the joint, Izz about the centre of mass.
SOLIDWORKS_LINK = {"m": 16.9219, "lc": 0.4815, "I": 1.37887}

# Table 2 as printed (strings keep the printed precision): time, then theta1, theta2 (deg), px, py (m) for elbow
# down, then the same for elbow up.
PAPER_TABLE_2 = [
    ["0", "0", "0", "2", "0", "0", "0", "2", "0"],
    ["0.1", "0.11", "0.015", "1.99", "0.004", "0.126", "-0.015", "1.99", "0.004"],
    ["0.2", "0.49", "0.16", "1.99", "0.02", "0.65", "-0.16", "1.99", "0.02"],
    ["0.3", "1.25", "0.67", "2", "0.05", "1.92", "-0.67", "2", "0.05"],
    ["0.4", "2.49", "1.92", "1.996", "0.12", "4.41", "-1.92", "1.996", "0.12"],
    ["0.5", "4.37", "4.37", "1.98", "0.21", "8.75", "-4.37", "1.98", "0.21"],
    ["0.6", "7.05", "8.64", "1.95", "0.39", "15.69", "-8.67", "1.95", "0.39"],
    ["0.7", "10.73", "15.43", "1.88", "0.62", "26.16", "-15.43", "1.88", "0.62"],
    ["0.8", "15.61", "25.6", "1.71", "0.927", "41.21", "-25.6", "1.71", "0.927"],
    ["0.9", "20", "40.09", "1.44", "1.20", "59.04", "-40.09", "1.44", "1.20"],
    ["1", "30", "60", "0.86", "1.5", "90", "-60", "0.86", "1.5"],
]
TABLE_2_COLUMNS = ["theta1_deg", "theta2_deg", "px_m", "py_m"]

# Section 5.8 as stated: (where in a Comparison, description, stated value, unit).
PAPER_SECTION_5_8 = [
    (("delta_kinetic",), "K_up(1) - K_down(1)", "243.02", "J"),
    (("delta_potential",), "V_up(1) - V_down(1)", "82.95", "J"),
    (("elbow_up", "tau_end", 0), "tau1 at t = 1 s, elbow up", "446.33", "N m"),
    (("elbow_up", "tau_max_abs", 0), "max abs tau1, elbow up", "900", "N m"),
    (("elbow_down", "tau_end", 0), "tau1 at t = 1 s, elbow down", "395.18", "N m"),
    (("elbow_down", "tau_max_abs", 0), "max abs tau1, elbow down", "820", "N m"),
    (("elbow_up", "tau_end", 1), "tau2 at t = 1 s, elbow up", "127", "N m"),
    (("elbow_up", "tau_max_abs", 1), "max abs tau2, elbow up", "300", "N m"),
    (("elbow_down", "tau_end", 1), "tau2 at t = 1 s, elbow down", "319.65", "N m"),
    (("elbow_down", "tau_max_abs", 1), "max abs tau2, elbow down", "330", "N m"),
]


def printed_tolerance(text: str) -> float:
    """Half a unit of the last printed digit: what rounding to the printed precision allows."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def classify(printed: str, computed: float) -> str:
    """Classify a printed value against the computed one.

    "ok" within rounding, "truncated" within one unit of the last digit, "sign" when only the sign is wrong (the
    magnitude is ok or truncated), otherwise "error".
    """
    value, tol = float(printed), printed_tolerance(printed) * (1 + 1e-9)
    diff = abs(value - computed)
    if diff <= tol:
        return "ok"
    if diff <= 2 * tol:
        return "truncated"
    if value * computed < 0 and abs(abs(value) - abs(computed)) <= 2 * tol:
        return "sign"
    return "error"
