"""Crocoddyl's FDDP on a least-effort move, run as a separate process in ``.venv-crocoddyl``.

``benchmarks/planning.py`` (``crocoddyl_case``) runs it; ``make bench`` makes the environment. It imports
Crocoddyl, Pinocchio and NumPy only.

The problem (``argv[1]``, JSON): the arm's exported URDF and gravity, rest to rest from ``q0`` to ``qf`` in
``duration`` on ``knots`` steps of Crocoddyl's ``euler`` or ``rk4`` integrator. The running cost is
``u^T u`` (a control residual of weight 2, Crocoddyl halving it); the end state is a terminal cost of weight
``terminal_weight``, since FDDP takes no equality constraint. Started from the straight line at rest with the
gravity torques (cold), or from the solution of the move to ``neighbour`` (warm, the goal moved as in the flat
planner's benchmark). Prints JSON: the medians of the timed solves, iterations, Crocoddyl's own cost, the end state's
error, its controls and states.

Crocoddyl 3.2.1 with Pinocchio 4.1.0 drops the nonlinear effects on its path without armature (a gravity torque
then accelerates the arm as if gravity were off); an armature of 1e-12 kg m^2 sends it through ABA, which holds.
"""

import json
import sys
import time

import crocoddyl
import numpy as np
import pinocchio as pin


def main() -> None:
    """Solve the problem of ``argv[1]`` and print the figures (the module docstring)."""
    spec = json.loads(sys.argv[1])
    with open(spec["urdf"], encoding="utf-8") as f:
        model = pin.buildModelFromXML(f.read())
    model.gravity = pin.Motion(np.array(spec["gravity"], dtype=float), np.zeros(3))
    n = model.nq
    q0 = np.array(spec["q0"], dtype=float)
    steps, dt = int(spec["knots"]), float(spec["duration"]) / int(spec["knots"])

    def problem(qf: np.ndarray) -> crocoddyl.ShootingProblem:
        state = crocoddyl.StateMultibody(model)
        actuation = crocoddyl.ActuationModelFull(state)
        running = crocoddyl.CostModelSum(state, n)
        effort = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, n))
        running.addCost("effort", effort, 2.0)
        terminal = crocoddyl.CostModelSum(state, n)
        goal = crocoddyl.ResidualModelState(state, np.concatenate([qf, np.zeros(n)]), n)
        terminal.addCost("goal", crocoddyl.CostModelResidual(state, goal), float(spec["terminal_weight"]))

        def integrated(costs: crocoddyl.CostModelSum, step: float) -> crocoddyl.ActionModelAbstract:
            dynamics = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs)
            dynamics.armature = np.full(n, 1e-12)
            if spec["integrator"] == "euler":
                return crocoddyl.IntegratedActionModelEuler(dynamics, step)
            return crocoddyl.IntegratedActionModelRK(dynamics, crocoddyl.RKType.four, step)

        return crocoddyl.ShootingProblem(
            np.concatenate([q0, np.zeros(n)]), [integrated(running, dt)] * steps, integrated(terminal, 0.0)
        )

    def solve(qf: np.ndarray, start: crocoddyl.SolverFDDP | None = None) -> crocoddyl.SolverFDDP:
        solver = crocoddyl.SolverFDDP(problem(qf))
        solver.th_stop = 1e-9
        if start is None:
            data = model.createData()
            xs = [np.concatenate([q0 + (qf - q0) * s, np.zeros(n)]) for s in np.linspace(0.0, 1.0, steps + 1)]
            us = [pin.computeGeneralizedGravity(model, data, x[:n]).copy() for x in xs[:-1]]
        else:
            xs, us = [np.array(x) for x in start.xs], [np.array(u) for u in start.us]
        solver.solve(xs, us, int(spec.get("max_iterations", 500)), False)
        return solver

    qf, near = np.array(spec["qf"], dtype=float), np.array(spec["neighbour"], dtype=float)
    cold, warm = [], []
    for _ in range(int(spec.get("repeats", 5))):
        begun = time.perf_counter()
        solver = solve(qf)
        cold.append(time.perf_counter() - begun)
        neighbour = solve(near)
        begun = time.perf_counter()
        again = solve(qf, neighbour)
        warm.append(time.perf_counter() - begun)
    us, xs = np.array(solver.us), np.array(solver.xs)
    print(
        json.dumps(
            {
                "crocoddyl": crocoddyl.__version__,
                "pinocchio": pin.__version__,
                "cold_s": float(np.median(cold)),
                "warm_s": float(np.median(warm)),
                "iterations": int(solver.iter),
                "warm_iterations": int(again.iter),
                "cost": float(np.sum(us**2) * dt),
                "end_error": float(np.abs(xs[-1] - np.concatenate([qf, np.zeros(n)])).max()),
                "dt": dt,
                "us": us.tolist(),
                "xs": xs.tolist(),
            }
        )
    )


if __name__ == "__main__":
    main()
