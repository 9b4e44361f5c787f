"""Side-by-side comparisons: the free-steering optimum against gravity turns, and loss sweeps.

:func:`compare` solves one problem three ways on the same model, from the same mesh (each
refined until its re-flight verifies it, see :func:`~ascent_opt.nlp.optimize.solve`):

* ``free steering``: :func:`~ascent_opt.nlp.optimize.solve` with ``steering="free"``,
  the thrust angle a control at every node;
* ``best gravity turn``: ``steering="gravity_turn"``, the optimizer picks only the
  pitch-over speed V_po, the kick angle delta and the throttle (alpha = 0 after the kick),
  best over several starts (:func:`best_gravity_turn`);
* ``hand-picked`` (optional): the same gravity turn with V_po and delta fixed by the user
  (``problem.replace(pitchover_speed_bounds=(v, v), pitchover_angle_bounds=(d, d))``);
  only the throttle is left to meet the targets.

Each is a restriction of the one before, so the objectives can only get worse down the
list (the table shows by how much, and where the velocity went). IPOPT finds local optima,
and the pitch-over problem has several: when a candidate comes out worse than the
restricted one after it, it is solved again from that solution (a warm start, a feasible
point of the wider problem) and the better optimum is kept, so the order holds.

:func:`vertical_launch` and :func:`vertical_launch_losses` set up and fly the lecture's
vertical launch at constant T/W (Stengel, Princeton MAE 342, "Launch Vehicle Design:
Trajectories and Aerodynamics", slide "Typical velocity loss due to drag during launch":
336 / 474 / 581 m/s for T/W = 2 / 3 / 4 at C_D S / m = 0.0002 m^2/kg).
"""

import functools
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .earth import Earth
from .models.atmosphere import Atmosphere
from .models.binding import model_for
from .models.signals import NONDIMENSIONAL, nondimensional, surface_unit
from .nlp.optimize import Solution, solve
from .phases import plan_phases
from .problem import Guidance, Problem, parse_objective, require_problem, to_dict
from .results import SUMMARY_SERIES, objective_unit, surface_units
from .simulation.losses import LossBudget
from .simulation.simulate import simulate
from .validation import ProblemError
from .vehicle import Stage, Vehicle

FREE = "free steering"
BEST_GRAVITY_TURN = "best gravity turn"
HAND_PICKED = "hand-picked"

@dataclass(frozen=True)
class ComparisonRow:
    """One solved candidate (one column of :meth:`Comparison.table`), in surface units:
    SI, angles in deg, load factors in g0, as :data:`ROW_UNITS` says (the units of
    ``solve --json``, :func:`ascent_opt.results.surface_units`).

    The numbers are the optimizer's: states at the nodes, loss integrals by the
    transcription's quadrature, peaks over the collocation points (where the path
    limits are enforced). ``solution`` holds everything else, including the CVODES
    re-flight. ``success`` only if the solve is verified (``outcome``); a failed solve
    keeps its last iterate's numbers.
    """

    label: str
    steering: str
    success: bool
    outcome: str  # verified, inaccurate, failed (ascent_opt.nlp.verify)
    status: str
    reasons: str  # what the verdict names ("; "-separated): the misses, or the failure
    objective: float
    final_mass: float
    final_speed: float
    final_time: float
    final_altitude: float
    final_flight_path_angle: float  # deg
    losses: dict  # ideal, gravity, drag, steering, rotation, achieved, total_loss (m/s)
    max_q: float
    max_q_time: float
    max_q_altitude: float
    max_load_factor: float
    max_load_factor_time: float
    max_load_factor_altitude: float
    max_axial_load_factor: float
    pitchover_speed: float | None
    pitchover_angle: float | None  # deg
    solution: Solution = field(repr=False, compare=False)

    @classmethod
    def from_solution(cls, label, sol):
        """The row of a solved (or failed) :class:`~ascent_opt.nlp.optimize.Solution`."""
        t_q, q, h_q = _peak(sol, "dynamic_pressure")
        t_n, n, h_n = _peak(sol, "load_factor")
        _, n_axial, _ = _peak(sol, "load_factor_axial")
        s = sol.summary()
        return cls(label, sol.steering, bool(sol.success), sol.outcome, sol.status,
                   "; ".join(sol.verdict.reasons), float(sol.objective),
                   float(s["final_mass"]), float(s["final_speed"]), float(s["final_time"]),
                   float(s["final_altitude"]), math.degrees(s["final_flight_path_angle"]),
                   sol.losses.as_dict(), q, t_q, h_q, n, t_n, h_n, n_axial,
                   sol.pitchover_speed, sol.pitchover_angle, sol)

    def to_dict(self):
        """Plain dict of every field but ``solution``, in the units of :data:`ROW_UNITS`
        (JSON-ready apart from NaN, which :func:`ascent_opt.results.dumps` writes as null)."""
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in self.__dict__.items()
                if k != "solution"}


#: Units of the numeric fields of a :class:`ComparisonRow` (``objective``: the unit of
#: the objective quantity, see :meth:`Comparison.units`): the surface units of the summary
#: entries of the same name, from the one units table
#: (:func:`ascent_opt.results.surface_units`).
ROW_UNITS = {"objective": "objective unit",
             **{f.name: surface_units()[f.name] for f in fields(ComparisonRow)
                if f.name in SUMMARY_SERIES or f.name == "pitchover_angle"}}


def _peak(sol, name):
    """``(time, value, altitude)`` of the largest ``name`` over all collocation points."""
    best = (math.nan, -math.inf, math.nan)
    for ph in sol.phases:
        v = ph.outputs[name]
        if v.size == 0:
            continue
        k = int(np.argmax(v))
        if v[k] > best[1]:
            best = (float(ph.point_time[k]), float(v[k]), float(ph.outputs["altitude"][k]))
    return best


@dataclass(frozen=True)
class Comparison:
    """Candidates solved on the same problem, model and mesh; ``rows`` in table order."""

    problem: Problem
    method: object
    rows: tuple

    @property
    def success(self):
        """True only if every candidate is verified."""
        return all(r.success for r in self.rows)

    def __getitem__(self, label):
        """The row called ``label`` (``"free steering"``, ``"best gravity turn"``, ...)."""
        for r in self.rows:
            if r.label == label:
                return r
        raise KeyError(f"no candidate {label!r}; candidates: "
                       + ", ".join(r.label for r in self.rows))

    @property
    def solutions(self):
        """The :class:`~ascent_opt.nlp.optimize.Solution` of each row, in order."""
        return tuple(r.solution for r in self.rows)

    @property
    def labels(self):
        """The candidates' labels, in table order."""
        return tuple(r.label for r in self.rows)

    def units(self):
        """``{field: unit}`` of the rows: :data:`ROW_UNITS` for this problem (the objective's
        unit; ``"nondimensional"`` lengths, speeds and times for a nondimensional problem)."""
        nd = nondimensional(self.problem)
        out = {"objective": surface_unit("objective", objective_unit(self.problem.objective),
                                         nondimensional=nd)[0]}
        signals = surface_units(self.problem.model, nondimensional=nd)
        out.update({k: signals[k] for k in ROW_UNITS if k != "objective"})
        return out

    def to_pandas(self):
        """A pandas DataFrame, one row per candidate (indexed by its label), the columns of
        :class:`ComparisonRow` in its surface units (losses as ``loss_<term>``)."""
        import pandas as pd

        rows = {}
        for r in self.rows:
            d = {f.name: getattr(r, f.name) for f in fields(r) if f.name not in ("solution",)}
            d.update({f"loss_{k}": v for k, v in d.pop("losses").items()})
            rows[d.pop("label")] = d
        return pd.DataFrame.from_dict(rows, orient="index")

    def table(self):
        """A side-by-side text table: one column per candidate, display units (kPa, km, deg;
        a nondimensional problem's plain numbers say so in the row names).

        A candidate that is not verified is headed ``<label> FAILED`` (IPOPT did not
        converge: its last iterate) or ``<label> INACCURATE`` (its re-flight misses); the
        reasons are printed under the table.
        """
        heads = [r.label if r.success else f"{r.label} {r.outcome.upper()}" for r in self.rows]
        lines = [(name, [fmt(r) for r in self.rows])
                 for name, fmt in _table_lines(self.units(), nondimensional(self.problem))]
        w0 = max(len(name) for name, _ in lines)
        widths = [max(len(h), *(len(cells[i]) for _, cells in lines), 10)
                  for i, h in enumerate(heads)]
        out = [f"{self.problem.name}: {self.problem.objective}, {method_text(self.method)}",
               " " * w0 + "".join(f"  {h:>{w}}" for h, w in zip(heads, widths, strict=True))]
        for name, cells in lines:
            out.append(f"{name:<{w0}}" + "".join(f"  {c:>{w}}"
                                                 for c, w in zip(cells, widths, strict=True)))
        for r in self.rows:
            if not r.success:
                verdict = r.solution.verdict
                out.append(f"{r.label}: {r.outcome} (IPOPT {r.status})")
                out += [f"  {d}" for d in (verdict.reasons if verdict is not None else
                                           r.solution.diagnosis)]
        return "\n".join(out)

    def to_dict(self):
        """Plain dict: problem name, method, success, ``rows`` and their ``units`` (the
        units of ``solve --json``: SI, angles in deg, load factors in g0), the problem."""
        return {
            "problem": self.problem.name,
            "description": self.problem.description,
            "objective_name": self.problem.objective,
            "method": method_text(self.method),
            "success": self.success,
            "nondimensional": nondimensional(self.problem),
            "rows": [r.to_dict() for r in self.rows],
            "units": self.units(),
            "definition": to_dict(self.problem),
        }

    def __repr__(self):
        """One line: problem, objective, transcription and each candidate's outcome and
        objective (the loss against the first); :meth:`table` has every number."""
        from .models.signals import unit_text

        try:
            unit = unit_text(self.units()["objective"])
            first = self.rows[0].objective if self.rows else math.nan
            cells = []
            for k, r in enumerate(self.rows):
                mark = "" if r.success else f" {r.outcome.upper()}"
                diff = f" ({r.objective - first:+.4g})" if k and math.isfinite(first) else ""
                cells.append(f"{r.label}{mark} {r.objective:.6g}{diff}")
            verdict = "all verified" if self.success else "NOT all verified"
            return (f"<Comparison {self.problem.name}: {verdict}, {self.problem.objective}, "
                    f"{method_text(self.method)}: {', '.join(cells)}"
                    f"{' ' + unit if unit else ''}>")
        except Exception:  # a repr never raises, whatever the rows hold
            return f"<Comparison {getattr(self.problem, 'name', '?')}: {len(self.rows)} rows>"

    def _repr_html_(self):
        """The headline rows of :meth:`table` as a small HTML table, one column per
        candidate, in display units (Jupyter)."""
        import html

        headline = {"verdict", "objective", "final mass", "final speed", "final time",
                    "total loss", "gravity loss", "drag loss", "steering loss", "max q",
                    "max load factor", "pitch-over speed", "pitch-over angle"}
        try:
            lines = [(name, [cell(r) for r in self.rows])
                     for name, cell in _table_lines(self.units(), nondimensional(self.problem))
                     if name.split(" [")[0].split(" (")[0] in headline]
        except Exception:  # a repr never raises, whatever the rows hold
            return f"<pre>{html.escape(repr(self))}</pre>"
        head = "".join(f"<th>{html.escape(r.label)}</th>" for r in self.rows)
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(name)}</th>"
                       + "".join(f"<td>{html.escape(str(c))}</td>" for c in cells) + "</tr>"
                       for name, cells in lines)
        caption = html.escape(f"{self.problem.name}: {self.problem.objective}, "
                              f"{method_text(self.method)}")
        return (f"<table><caption>{caption}</caption><tr><th></th>{head}</tr>{body}"
                "</table>")


def _num(x, fmt, scale=1.0):
    if x is None or not math.isfinite(x):
        return "-"
    text = format(x * scale, fmt)
    if text.lstrip("+-").strip("0.") == "":  # no "-0.000" for a value that rounds to zero
        text = format(0.0, fmt)
    return text


#: Rows of :meth:`Comparison.table`: ``(text, field or losses.<term>, number format)``;
#: the unit in the row name is the field's display unit (:func:`surface_unit`).
_TABLE_LINES = (
    ("verdict", "outcome", None),
    ("objective", "objective", ".6g"),
    ("final mass", "final_mass", ".1f"),
    ("final speed", "final_speed", ".1f"),
    ("final time", "final_time", ".2f"),
    ("final altitude", "final_altitude", ".3f"),
    ("final flight-path angle", "final_flight_path_angle", ".3f"),
    ("ideal delta-V", "losses.ideal", ".1f"),
    ("gravity loss", "losses.gravity", ".1f"),
    ("drag loss", "losses.drag", ".1f"),
    ("steering loss", "losses.steering", ".1f"),
    ("Earth rotation", "losses.rotation", "+.1f"),
    ("total loss", "losses.total_loss", ".1f"),
    ("max q", "max_q", ".2f"),
    ("  at time", "max_q_time", ".1f"),
    ("  at altitude", "max_q_altitude", ".2f"),
    ("max load factor", "max_load_factor", ".3f"),
    ("  at time", "max_load_factor_time", ".1f"),
    ("  at altitude", "max_load_factor_altitude", ".2f"),
    ("max axial load factor", "max_axial_load_factor", ".3f"),
    ("pitch-over speed", "pitchover_speed", ".2f"),
    ("pitch-over angle", "pitchover_angle", ".3f"),
)


def _table_lines(units, nd=False):
    """``[(row name, cell of a row)]`` of the table, the row's ``units`` shown in display
    units (km, kPa), or as plain numbers marked ``(nondimensional)``."""
    out = []
    for text, key, fmt in _TABLE_LINES:
        name, _, term = key.partition(".")
        scale = 1.0
        if fmt is None or name == "objective":
            row = text
        else:
            unit, scale = surface_unit(name, units[name], display=True, nondimensional=nd)
            if unit.startswith(NONDIMENSIONAL):
                row = f"{text} ({unit})"
                fmt = fmt[:1].replace(".", "") + ".6g"
            else:
                row = f"{text} [{unit}]"

        def cell(r, name=name, term=term, fmt=fmt, scale=scale):
            value = getattr(r, name)
            value = value[term] if term else value
            return value if fmt is None else _num(value, fmt, scale)

        out.append((row, cell))
    return out


#: Row names of :meth:`Comparison.table`, top to bottom (a dimensional problem).
TABLE_ROWS = tuple(name for name, _ in _table_lines(ROW_UNITS))


def hand_picked_problem(problem: Problem, hand_picked) -> Problem:
    """``problem`` with the pitch-over speed and kick angle pinned to the user's choice.

    ``hand_picked`` is a :class:`~ascent_opt.problem.Guidance` (its ``pitchover_speed``
    m/s and ``pitchover_angle`` deg are used) or a pair ``(speed m/s, angle deg)``.
    """
    if isinstance(hand_picked, Guidance):
        v, d = hand_picked.pitchover_speed, hand_picked.pitchover_angle
        guidance = hand_picked
    else:
        try:
            v, d = (float(a) for a in hand_picked)
        except (TypeError, ValueError):
            raise ProblemError(
                f"hand_picked = {hand_picked!r}: give a Guidance or a pair "
                "(pitch-over speed m/s, pitch-over angle deg)") from None
        guidance = Guidance(program="gravity_turn", pitchover_speed=v, pitchover_angle=d,
                            throttle=problem.guidance.throttle)
    if problem.initial.flight_path_angle < 90.0 - 1e-9:
        raise ProblemError(
            f"hand_picked: problem {problem.name!r} starts at flight-path angle "
            f"{problem.initial.flight_path_angle:g} deg, not vertically, so it has no pitch-over "
            "to pick; leave hand_picked out")
    if v <= problem.initial.speed:
        raise ProblemError(
            f"hand_picked pitch-over speed = {v:g} m/s: must exceed the initial speed "
            f"{problem.initial.speed:g} m/s")
    return problem.replace(pitchover_speed_bounds=(v, v), pitchover_angle_bounds=(d, d),
                           guidance=replace(guidance, program="gravity_turn"))


#: Pitch-over speeds, as fractions of ``pitchover_speed_bounds``, at which
#: :func:`best_gravity_turn` also solves the gravity turn with the speed pinned.
PITCHOVER_STARTS = (0.25, 0.5, 0.75)


def compare(problem: Problem, hand_picked: Guidance | tuple | None = None, method=None,
            pitchover_starts: tuple = PITCHOVER_STARTS, **solve_options) -> Comparison:
    """Solve ``problem`` with free steering, as the best gravity turn and (optionally) as a
    hand-picked gravity turn, all on the same model and from the same mesh.

    Parameters
    ----------
    problem : Problem
        A flat-model problem (the optimizer's); its objective, limits and targets hold for
        every candidate.
    hand_picked : Guidance or (float, float), optional
        The user's pitch-over: a Guidance (``pitchover_speed`` m/s, ``pitchover_angle``
        deg) or a pair ``(speed, angle)``. Solved as a gravity turn with both pinned; only
        the throttle is free.
    method : transcription, optional
        As for :func:`~ascent_opt.nlp.optimize.solve` (default: its default mesh).
    pitchover_starts : sequence of float
        Pinned pitch-over speeds the best gravity turn also starts from
        (:func:`best_gravity_turn`); ``()`` for the direct solve alone.
    **solve_options
        Passed to every :func:`~ascent_opt.nlp.optimize.solve` call (``ipopt``, ``log_file``).

    Returns
    -------
    Comparison
        ``rows`` in the order free steering, best gravity turn, hand-picked;
        ``success`` only if every candidate is verified.
    """
    require_problem(problem)
    if not model_for(problem).gravity_turn:
        raise ProblemError(f"problem {problem.name!r} has model = {problem.model!r}: compare "
                           "sets free steering beside gravity turns, which only the 'flat' "
                           "model flies; solve it with steering = 'free' instead")
    pinned = hand_picked_problem(problem, hand_picked) if hand_picked is not None else None
    solutions = [solve(free_steering_problem(problem), method, "free", **solve_options),
                 best_gravity_turn(problem, method, pitchover_starts, **solve_options)]
    if pinned is not None:
        solutions.append(solve(pinned, method, "gravity_turn", **solve_options))
    for k in range(len(solutions) - 2, -1, -1):  # each from the one it restricts to
        solutions[k] = _not_worse_than(solutions[k], solutions[k + 1], solve_options)
    labels = (FREE, BEST_GRAVITY_TURN, HAND_PICKED)
    rows = tuple(ComparisonRow.from_solution(label, sol)
                 for label, sol in zip(labels, solutions, strict=False))
    return Comparison(problem, method if method is not None else rows[0].solution.method, rows)


def free_steering_problem(problem: Problem) -> Problem:
    """``problem`` as the free-steering candidate flies it: where the model cannot steer
    from rest (the polar ``flat`` model divides by the speed) and the problem names no
    tower, the tower is cleared by a vertical rise to the lowest pitch-over speed the
    gravity turns may use (``pitchover_speed_bounds[0]``), so every candidate clears the
    same tower; the solution's first phase, ``tower_clearance``, says so."""
    ini = problem.initial
    needs = (model_for(problem).singular_at_rest and ini.speed == 0 and ini.tower is None)
    if not needs:
        return problem
    return problem.replace(initial=replace(ini, tower_speed=problem.pitchover_speed_bounds[0]))


def best_gravity_turn(problem: Problem, method=None, starts=PITCHOVER_STARTS,
                      **solve_options) -> Solution:
    """The optimal gravity turn (pitch-over speed and angle, throttle), over several starts.

    The pitch-over problem has several local optima, and IPOPT finds the one nearest its
    guess. Besides the direct solve, the turn is solved with the pitch-over speed pinned
    at each of ``starts`` (fractions of ``problem.pitchover_speed_bounds``, the kick angle
    free); the best of those, as a warm start, is solved again with the speed free, and
    the better of that and the direct solve is returned. On ascent200 with
    HermiteSimpson(40) the direct solve gives 4800.9 m/s at the 300 m/s bound, the
    starts 4806.9 m/s at 141.5 m/s. It is the best of these starts, not a global optimum:
    ascent200's local optima lie within 8 m/s of each other (4807.5 m/s at 65.6 m/s from a
    start at 50 m/s). ``starts=()`` is the direct solve alone.
    """
    bad = [f for f in starts if not 0.0 <= f <= 1.0]
    if bad:
        raise ProblemError(f"best_gravity_turn: starts = {tuple(starts)!r}: every start is a "
                           f"fraction of pitchover_speed_bounds in [0, 1]; {bad[0]!r} is not")
    direct = solve(problem, method, "gravity_turn", **solve_options)
    if not any(ph.ends_at_pitchover for ph in plan_phases(problem, "gravity_turn")):
        return direct  # no vertical rise: no pitch-over speed to choose
    lo, hi = problem.pitchover_speed_bounds
    lo = max(lo, problem.initial.speed + 1e-3)  # as the optimizer bounds it
    speeds = sorted({lo + f * (hi - lo) for f in starts}) if hi > lo else []
    pinned = [solve(problem.replace(pitchover_speed_bounds=(v, v)), method, "gravity_turn",
                    **solve_options) for v in speeds]
    if not pinned:
        return direct
    start = functools.reduce(lambda a, b: b if _better(b, a) else a, pinned)
    return _not_worse_than(direct, start, solve_options)


def _better(a, b):
    """Whether Solution ``a`` is better than ``b``: verified beats converged beats failed,
    then the better objective in the sense of ``a``'s problem (maximize or minimize)."""
    rank_a, rank_b = (_rank(s) for s in (a, b))
    if rank_a != rank_b:
        return rank_a > rank_b
    if not a.converged:
        return False
    maximize = parse_objective(a.problem.objective)[0] == "maximize"
    return a.objective > b.objective if maximize else a.objective < b.objective


def _rank(sol):
    return 2 if sol.success else 1 if sol.converged else 0


def _not_worse_than(sol, restricted, solve_options):
    """``sol``, or when ``restricted`` (the solution of a restriction of its problem) is
    better, ``sol``'s problem solved again warm-started from ``restricted``; and if that
    is still worse than ``restricted``, ``restricted`` itself, which is a feasible point of
    ``sol``'s problem too (a gravity turn is one free-steering path; a hand-picked
    pitch-over within the bounds is one gravity turn). So the order of a comparison holds
    by construction: no candidate is worse than one its problem contains."""
    if not _better(restricted, sol) or restricted.resimulation is None:
        return sol
    again = solve(sol.problem, sol.method, sol.steering, warm_start=restricted, **solve_options)
    best = again if _better(again, sol) else sol
    if _better(restricted, best) and _contains(sol, restricted):
        return restricted
    return best


def _contains(sol, restricted):
    """Whether ``restricted``'s optimum is a feasible point of ``sol``'s problem."""
    if sol.steering == "free":
        return restricted.steering in ("gravity_turn", "free")
    lo, hi = sol.problem.pitchover_speed_bounds
    a_lo, a_hi = sol.problem.pitchover_angle_bounds
    v, d = restricted.pitchover_speed, restricted.pitchover_angle
    return (v is not None and d is not None and lo <= v <= hi and a_lo <= d <= a_hi)


def method_text(method):
    """Readable transcription of a solve: ``HermiteSimpson(intervals=40)``, or one per
    phase when the phases differ (a Solution holds one transcription per phase)."""
    if isinstance(method, (tuple, list)):
        if len(set(map(repr, method))) == 1:
            return repr(method[0])
        return "[" + ", ".join(repr(m) for m in method) + "]"
    return repr(method)


# ---------------------------------------------------------------- the lecture's vertical launch

LECTURE_G0 = 9.807  # m/s^2, the lecture's g_o
#: Stengel's drag-loss table, vertical launch, C_D S / m = 0.0002 m^2/kg, to 80 km (m/s).
LECTURE_DRAG_LOSS = {2.0: 336.0, 3.0: 474.0, 4.0: 581.0}


def vertical_launch(thrust_to_weight, drag_parameter=2e-4, stop_altitude=80e3, mass=100.0,
                    drag_coefficient=0.2, burn_time=400.0) -> Problem:
    """The lecture's vertical launch at constant thrust-to-weight ratio.

    Flat earth, g = 9.807 m/s^2 constant, exponential atmosphere rho = 1.225 exp(-h / 9042 m),
    start at rest, vertical flight to ``stop_altitude`` (m). The mass (``mass``, kg) is held
    constant by a huge specific impulse (1e7 s), so T/W stays at ``thrust_to_weight``; the
    reference area is ``drag_parameter * mass / drag_coefficient`` so that
    C_D S / m = ``drag_parameter`` (m^2/kg). ``burn_time`` (s) sizes the (negligible)
    propellant so the motor outlasts the climb.
    """
    tw = float(thrust_to_weight)
    if not tw > 1.0:
        raise ProblemError(f"thrust_to_weight = {tw:g}: must exceed 1 to leave the pad")
    if not drag_parameter >= 0.0:
        raise ProblemError(f"drag_parameter = {drag_parameter:g} m^2/kg: must be zero or positive")
    isp = 1e7
    thrust = tw * mass * LECTURE_G0
    prop = burn_time * thrust / (isp * LECTURE_G0)
    stage = Stage(dry_mass=mass - prop, propellant_mass=prop, thrust_vac=thrust, isp_vac=isp,
                  reference_area=drag_parameter * mass / drag_coefficient,
                  drag_coefficient=drag_coefficient, name="constant-mass motor")
    return Problem(vehicle=Vehicle((stage,), name="lecture point mass"),
                   name=f"vertical_launch_tw{tw:g}", model="flat", earth=Earth(g0=LECTURE_G0),
                   atmosphere=Atmosphere("exponential"), guidance=Guidance(program="vertical"),
                   steering="vertical", objective="maximize final_speed",
                   stop_altitude=stop_altitude)


def vertical_launch_losses(thrust_to_weight, drag_parameter=2e-4, stop_altitude=80e3
                           ) -> LossBudget:
    """Speed budget (m/s) of :func:`vertical_launch` flown by the simulator.

    With the defaults, ``.drag`` is the lecture's drag-loss table: 333.1 / 471.1 / 577.0 m/s
    for T/W = 2 / 3 / 4 (lecture: 336 / 474 / 581, read from a plot).
    """
    return simulate(vertical_launch(thrust_to_weight, drag_parameter, stop_altitude)).losses


@dataclass(frozen=True)
class LossSweep:
    """Speed budgets of the vertical launch over a grid of T/W and C_D S / m.

    ``drag``, ``gravity`` and ``total`` are arrays of shape
    ``(len(drag_parameter), len(thrust_to_weight))`` in m/s.
    """

    thrust_to_weight: np.ndarray
    drag_parameter: np.ndarray  # m^2/kg
    stop_altitude: float  # m
    drag: np.ndarray
    gravity: np.ndarray

    def __post_init__(self):
        for a in (self.thrust_to_weight, self.drag_parameter, self.drag, self.gravity):
            a.setflags(write=False)

    @property
    def total(self):
        """Gravity plus drag loss (m/s); a vertical flight has no steering loss."""
        return self.drag + self.gravity

    def to_pandas(self):
        """Long table: one row per (C_D S / m, T/W) with the losses (needs pandas)."""
        import pandas as pd

        k, t = np.meshgrid(self.drag_parameter, self.thrust_to_weight, indexing="ij")
        return pd.DataFrame({"drag_parameter": k.ravel(), "thrust_to_weight": t.ravel(),
                             "drag_loss": self.drag.ravel(), "gravity_loss": self.gravity.ravel(),
                             "total_loss": self.total.ravel()})


def loss_sweep(thrust_to_weight, drag_parameter=(2e-4,), stop_altitude=80e3) -> LossSweep:
    """Fly :func:`vertical_launch` for every T/W and C_D S / m (m^2/kg) in the grid."""
    tw = np.atleast_1d(np.asarray(thrust_to_weight, dtype=float))
    kd = np.atleast_1d(np.asarray(drag_parameter, dtype=float))
    drag = np.empty((kd.size, tw.size))
    grav = np.empty_like(drag)
    for i, k in enumerate(kd):
        for j, n in enumerate(tw):
            budget = vertical_launch_losses(n, k, stop_altitude)
            drag[i, j], grav[i, j] = budget.drag, budget.gravity
    return LossSweep(tw.copy(), kd.copy(), float(stop_altitude), drag, grav)


__all__ = ["best_gravity_turn", "PITCHOVER_STARTS", "Comparison", "ComparisonRow", "compare",
           "hand_picked_problem", "vertical_launch",
           "vertical_launch_losses", "loss_sweep", "LossSweep", "LECTURE_DRAG_LOSS",
           "TABLE_ROWS", "FREE", "BEST_GRAVITY_TURN", "HAND_PICKED"]
