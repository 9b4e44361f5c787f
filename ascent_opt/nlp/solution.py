"""Optimizer results: immutable solved phases and solutions; failure is data."""

import math
from dataclasses import dataclass, field

import numpy as np

from ..problem import Problem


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

    def __post_init__(self):
        self.freeze()

    def freeze(self):
        """Make every array read-only (results are immutable)."""
        for a in (self.time, self.control_time, self.point_time, self.hamiltonian):
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
        for d in (self.states, self.controls, self.point_states, self.outputs,
                  self.costates or {}):
            for a in d.values():
                if isinstance(a, np.ndarray):
                    a.setflags(write=False)


@dataclass(frozen=True)
class Solution:
    """A solved (or failed) optimal ascent. Failure is data: read ``verdict``.

    ``success`` is True only for a *verified* solution: IPOPT converged (``converged``)
    and the independent re-flight meets every path limit and target within the
    problem's tolerances (:mod:`ascent_opt.nlp.verify`). ``outcome`` says which of
    ``verified``, ``inaccurate``, ``failed`` or ``unverified`` it is.
    """

    problem: Problem
    method: tuple  # the transcription of each phase
    steering: str
    converged: bool  # IPOPT converged on the mesh (not yet a verified answer)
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
    mesh_history: tuple = ()  # (nodes, largest error, worst miss / allowed) per pass
    verdict: object = None  # ascent_opt.nlp.verify.Verdict
    linear_tangent: tuple | None = None  # (a, b 1/s) of tan(theta) = a + b t, if flown
    refinement: str = ""  # how the mesh refinement ended, in words ("" if none)
    #: d(objective) / d(limit) of each path limit in force, per unit of its Limits field
    #: (``ascent_opt.nlp.optimize.shadow_prices``); empty unless IPOPT converged
    shadow_prices: dict = field(default_factory=dict)
    #: The solve on a mesh twice as fine, from this one, that estimates the discretization
    #: error of its objective and sensitivities (None where no estimate was made)
    finer: object = field(default=None, repr=False)
    objective_function: object = field(default=None, repr=False)  # a callable objective
    targets_function: object = field(default=None, repr=False)  # callable targets
    raw: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        for a in (a for a in self.raw.values() if isinstance(a, np.ndarray)):
            a.setflags(write=False)
        for ph in self.phases:
            ph.freeze()

    def __setstate__(self, state):  # unpickled arrays come back writable
        self.__dict__.update(state)
        self.__post_init__()

    @property
    def success(self):
        """True only if verified: converged and re-flown within every tolerance."""
        return self.verdict is not None and self.verdict.success

    @property
    def outcome(self):
        """``verified``, ``inaccurate``, ``failed`` or ``unverified``."""
        return self.verdict.outcome if self.verdict is not None else (
            "unverified" if self.converged else "failed")

    @property
    def final(self):
        """Final state by name (SI)."""
        last = self.phases[-1]
        return {k: float(v[-1]) for k, v in last.states.items()}

    @property
    def final_time(self):
        """Final time of the collocated solution (s)."""
        return float(self.phases[-1].time[-1])

    def series(self, name):
        """``(time, values)`` of a state, control or output over all phases (SI,
        radians)."""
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

    def to_pandas(self, nodes=False):
        """A pandas DataFrame (needs pandas): the CVODES re-flight's series indexed by time
        (as :meth:`Trajectory.to_pandas`), or with ``nodes=True`` the collocated states and
        model outputs at the points where the NLP enforces its dynamics and limits, one row
        per point with its ``phase``; SI units and radians."""
        import pandas as pd

        if not nodes:
            if self.resimulation is None:
                raise ValueError("this Solution has no re-flight (resimulate=False): use "
                                 "to_pandas(nodes=True)")
            return self.resimulation.to_pandas()
        frames = [pd.DataFrame({"phase": ph.name, **ph.point_states, **ph.outputs},
                               index=pd.Index(ph.point_time, name="time"))
                  for ph in self.phases]
        return pd.concat(frames)

    def summary(self):
        """Headline numbers as a plain dict, the CLI ``--json`` keys: SI units, angles in
        radians (``final_flight_path_angle``), except ``pitchover_angle`` in deg as the
        problem gives it. ``solve --json`` shows them in the problem's units, angles in
        degrees (:func:`ascent_opt.results.result_document`)."""
        tq, q = self.series("dynamic_pressure")
        tn, n = self.series("load_factor")
        f = self.final
        end = self.phases[-1].outputs
        speed = f["V"] if "V" in f else float(end["speed"][-1])
        verdict = self.verdict
        d = {
            "success": bool(self.success),
            "outcome": self.outcome,
            "verdict": verdict.text() if verdict is not None else self.outcome,
            "converged": bool(self.converged),
            "status": self.status,
            "iterations": int(self.iterations),
            "objective": float(self.objective),
            "objective_name": self.problem.objective,
            "method": repr(self.method[0]) if len(set(self.method)) == 1
            else [repr(m) for m in self.method],
            "mesh_errors": list(self.mesh_errors),
            "mesh_history": [list(h) for h in self.mesh_history],
            "refinement": self.refinement,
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
            "linear_tangent": None if self.linear_tangent is None else list(self.linear_tangent),
            "phases": [{"name": ph.name, "start": float(res.time[0]),
                        "end": float(res.time[-1])}
                       for ph, res in zip(self.plan, self.phases, strict=True)],
            "tower_clearance": next(({"until": ph.ends_at[0], "value": ph.ends_at[1],
                                      "end": float(res.time[-1])}
                                     for ph, res in zip(self.plan, self.phases, strict=True)
                                     if ph.ends_at), None),
            "losses": self.losses.as_dict(),
            "checks": [] if verdict is None else [c.as_dict() for c in verdict.checks],
            "resim_final_error": dict(self.resim_final_error),
            "resim_max_path_violation": self.resim_max_path_violation,
            "diagnosis": list(self.diagnosis),
            "shadow_prices": dict(self.shadow_prices),
        }
        return d

    def __repr__(self):
        """One line: problem, outcome, objective with its unit, final time, transcription
        and solve time (``summary()`` has every number, ``phases`` the arrays)."""
        from ..models.signals import nondimensional

        try:
            nd = nondimensional(self.problem)
            sense, _, quantity = str(self.problem.objective).partition(" ")
            unit = "" if nd else {"final_mass": " kg", "final_speed": " m/s",
                                  "final_altitude": " m", "final_time": " s",
                                  "total_loss": " m/s"}.get(quantity, "")
            methods = sorted(set(map(repr, self.method)))
            method = methods[0] if len(methods) == 1 else f"{len(self.method)} transcriptions"
            outcome = self.outcome
            if outcome in ("inaccurate", "failed"):
                reasons = tuple(self.verdict.reasons) if self.verdict is not None else ()
                why = str(reasons[0]) if reasons else f"IPOPT {self.status}"
                outcome += f" ({why if len(why) <= 90 else why[:87] + '...'})"
            return (f"<Solution {self.problem.name}: {outcome}, {sense} {quantity} "
                    f"{self.objective:.6g}{unit}, t_f {self.final_time:.5g}"
                    f"{'' if nd else ' s'}{' (nondimensional)' if nd else ''}, "
                    f"{self.steering} steering, {method}, {self.iterations} iterations, "
                    f"{self.build_seconds + self.solve_seconds:.2g} s>")
        except Exception:  # a repr never raises, whatever the solve left behind
            return f"<Solution {getattr(self.problem, 'name', '?')}: {self.status}>"

    def _repr_html_(self):
        """The headline numbers as a small HTML table (Jupyter); angles in deg, q in kPa,
        nondimensional problems as plain numbers."""
        import html

        from ..models.signals import nondimensional

        try:
            s = self.summary()
            nd = nondimensional(self.problem)
        except Exception:  # a repr never raises, whatever the solve left behind
            return f"<pre>{html.escape(repr(self))}</pre>"

        def unit(u):
            return "(nondimensional)" if nd and u not in ("deg", "g0", "") else u

        km, kpa = (1.0, 1.0) if nd else (1e-3, 1e-3)
        quantity = s["objective_name"].partition(" ")[2]
        objective_unit = {"final_mass": "kg", "final_speed": "m/s", "final_altitude": "m",
                          "final_time": "s", "total_loss": "m/s"}.get(quantity, "")
        rows = [
            ("outcome", "", s["outcome"]),
            ("verdict", "", s["verdict"] if len(s["verdict"]) <= 300
             else s["verdict"][:297] + "..."),
            ("objective", unit(objective_unit), f"{s['objective_name']} = {s['objective']:.6g}"),
            ("final time", unit("s"), f"{s['final_time']:.5g}"),
            ("final mass", unit("kg"), f"{s['final_mass']:.6g}"),
            ("final altitude", unit("km"), f"{s['final_altitude'] * km:.5g}"),
            ("final speed", unit("m/s"), f"{s['final_speed']:.5g}"),
            ("max q", unit("kPa"), f"{s['max_q'] * kpa:.4g}"),
            ("max load factor", "g0", f"{s['max_load_factor']:.4g}"),
            ("total loss", unit("m/s"), f"{s['losses']['total_loss']:.5g}"),
            ("steering", "", s["steering"]),
            ("method", "", s["method"] if isinstance(s["method"], str)
             else ", ".join(s["method"])),
            ("IPOPT", "", f"{s['status']}, {s['iterations']} iterations"),
            ("build + solve", "s", f"{s['build_seconds'] + s['solve_seconds']:.3g}"),
        ]
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(name)}</th>"
                       f"<td>{html.escape(value)}</td><td>{html.escape(u)}</td></tr>"
                       for name, u, value in rows)
        return (f"<table><caption>Solution {html.escape(self.problem.name)}</caption>"
                f"{body}</table>")


class SolveError(RuntimeError):
    """Raised by :func:`solve` with ``raise_on_failure=True`` for any solve that is not
    verified; ``.solution`` holds the data."""

    def __init__(self, solution):
        verdict = solution.verdict
        super().__init__(verdict.text() if verdict is not None else
                         f"IPOPT: {solution.status}; " + "; ".join(solution.diagnosis))
        self.solution = solution
