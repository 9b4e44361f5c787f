"""Optimizer results: immutable solved phases and solutions; failure is data."""

import math
from dataclasses import dataclass, field

import numpy as np

from .problem import Problem


@dataclass(frozen=True)
class PhaseResult:
    """One solved phase: node times (s) and named series (SI)."""

    name: str
    time: np.ndarray  # state nodes
    states: dict
    control_time: np.ndarray
    controls: dict
    point_time: np.ndarray  # where dynamics and path limits are enforced
    point_states: dict  # states at point_time
    outputs: dict  # model outputs at point_time
    costates: dict | None = None  # at point_time (Radau only; NaN for held states)
    hamiltonian: np.ndarray | None = None


@dataclass(frozen=True)
class Solution:
    """A solved (or failed) optimal ascent. Failure is data: read ``status``, ``diagnosis``."""

    problem: Problem
    method: tuple  # the transcription of each phase
    steering: str
    success: bool
    status: str
    iterations: int
    objective: float  # in the unit of the objective quantity, sign as stated
    build_seconds: float
    solve_seconds: float
    phases: tuple
    plan: tuple
    pitchover_speed: float | None
    pitchover_angle: float | None  # deg
    losses: object  # LossBudget from the collocation quadrature
    diagnosis: tuple = ()
    resimulation: object = None  # Trajectory re-flown with the optimal controls
    resim_final_error: dict = field(default_factory=dict)
    resim_max_path_violation: float = math.nan
    mesh_errors: tuple = ()  # largest relative defect of an explicit integration, per phase
    mesh_history: tuple = ()  # (nodes, largest error) per mesh-refinement pass
    raw: dict = field(default_factory=dict, repr=False)

    @property
    def final(self):
        """Final state by name (SI)."""
        last = self.phases[-1]
        return {k: float(v[-1]) for k, v in last.states.items()}

    @property
    def final_time(self):
        return float(self.phases[-1].time[-1])

    def series(self, name):
        """``(time, values)`` of a state, control or output over all phases."""
        ts, vs = [], []
        for ph in self.phases:
            for t_key, src in (("time", ph.states), ("control_time", ph.controls),
                               ("point_time", ph.outputs)):
                if name in src:
                    ts.append(getattr(ph, t_key))
                    vs.append(src[name])
                    break
        if not ts:
            raise KeyError(f"no series {name!r}")
        return np.concatenate(ts), np.concatenate(vs)

    def summary(self):
        """Headline numbers as a plain dict (SI units), CLI ``--json`` keys."""
        tq, q = self.series("dynamic_pressure")
        tn, n = self.series("load_factor")
        f = self.final
        end = self.phases[-1].outputs
        speed = f["V"] if "V" in f else float(end["speed"][-1])
        d = {
            "success": bool(self.success),
            "status": self.status,
            "iterations": int(self.iterations),
            "objective": float(self.objective),
            "objective_name": self.problem.objective,
            "method": repr(self.method[0]) if len(set(self.method)) == 1
            else [repr(m) for m in self.method],
            "mesh_errors": list(self.mesh_errors),
            "steering": self.steering,
            "build_seconds": self.build_seconds,
            "solve_seconds": self.solve_seconds,
            "final_time": self.final_time,
            "final_mass": f["m"],
            "final_altitude": float(end["altitude"][-1]),
            "final_speed": speed,
            "final_flight_path_angle": float(end["flight_path_angle"][-1]),
            "max_q": float(np.max(q)),
            "max_q_time": float(tq[np.argmax(q)]),
            "max_load_factor": float(np.max(n)),
            "max_load_factor_time": float(tn[np.argmax(n)]),
            "pitchover_speed": self.pitchover_speed,
            "pitchover_angle": self.pitchover_angle,
            "losses": self.losses.as_dict(),
            "resim_final_error": self.resim_final_error,
            "resim_max_path_violation": self.resim_max_path_violation,
            "diagnosis": list(self.diagnosis),
        }
        return d


class SolveError(RuntimeError):
    """Raised by :func:`solve` with ``raise_on_failure=True``; ``.solution`` holds the data."""

    def __init__(self, solution):
        super().__init__(f"IPOPT: {solution.status}; " + "; ".join(solution.diagnosis))
        self.solution = solution
