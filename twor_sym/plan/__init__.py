"""Optimal motions: the least-energy (or least-effort, least-time) move of any arm, solved and certified."""

from twor_sym.plan.certify import Certificate, certify
from twor_sym.plan.flat import FlatPlan, plan_flat
from twor_sym.plan.objectives import OBJECTIVES, exact_cost
from twor_sym.plan.transcription import Plan, plan_motion

__all__ = ["OBJECTIVES", "Certificate", "FlatPlan", "Plan", "certify", "exact_cost", "plan_flat", "plan_motion"]
