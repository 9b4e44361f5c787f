"""Plots of flights, optimal solutions, velocity-loss budgets and wind loads (matplotlib).

Every ``plot_x(obj, ..., ax=None, **style)`` draws on ``ax`` (a new
:class:`matplotlib.figure.Figure` when None) and returns the Axes; the dashboards
(:func:`dashboard`, :func:`plot_problem`, :func:`loads_dashboard`) return the Figure.
Nothing here touches pyplot: no global figure, no ``plt.show()``; save with
``fig.savefig(path)`` or let Jupyter display the returned Figure.

Axis labels and units come from the model's signal tables
(:mod:`ascent_opt.models.dynamics`: ``Model.states``, ``controls``, ``outputs``), shown through
the one rule of every surface, :func:`ascent_opt.models.signals.surface_unit` with
``display=True``: deg for rad, g0 for load factors, kPa for Pa, km for lengths, t for
large masses; a nondimensional problem's axes say "nondimensional".

A :class:`~ascent_opt.nlp.optimize.Solution` is drawn as its CVODES re-flight (line) with
the collocation points as markers: the markers are what IPOPT saw, the line is what
the vehicle would fly with the optimal controls.
"""

import math
import numbers
import re
from dataclasses import dataclass, replace

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from .models.signals import Signal, nondimensional, surface_unit, unit_text
from .pathlimits import active
from .results import EXTRA_SIGNALS, series_signals
from .simulation.losses import LOSS_SERIES, LossBudget
from .simulation.trajectory import Trajectory

#: rc settings of every figure made here (applied while drawing, never globally).
STYLE = {
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.labelsize": 9.5,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
}

_ALPHA_MIN_SPEED = 1.0  # m/s: below this air speed the angle of attack is not drawn
_EVENT_TEXT = {"pitchover": "pitch-over", "burnout": "burn-out", "staging": "staging",
               "stop_altitude": "stop altitude", "ground_impact": "impact"}


# ---------------------------------------------------------------- signals and units


def signals(kind="flat"):
    """Every named series of a ``kind`` (flat, cartesian or round) flight as ``{name: Signal}``.

    The model's tables (:func:`ascent_opt.results.series_signals`: controls, states,
    outputs, loss integrals) plus time, speed and the pitch attitude.
    """
    table = series_signals(kind)
    for s in EXTRA_SIGNALS:
        table.setdefault(s.name, s)
    return table


def display_unit(name, unit, values=None, nondimensional=False):
    """``(display unit, factor)``: SI value times factor is the plotted value
    (:func:`ascent_opt.models.signals.surface_unit` with ``display=True``)."""
    return surface_unit(name, unit, display=True, nondimensional=nondimensional, values=values)


def axis_label(name, kind="flat", values=None, nondimensional=False):
    """``"Label [unit]"`` of a series, from the signal table, in display units
    (``"Altitude (nondimensional)"`` for a nondimensional problem)."""
    sig = signals(kind).get(name, Signal(name, "", name.replace("_", " ")))
    unit, _ = display_unit(name, sig.unit, values, nondimensional)
    text = sig.label[:1].upper() + sig.label[1:]
    shown = unit_text(unit)
    if not shown:
        return text
    return f"{text} {shown}" if shown.startswith("(") else f"{text} [{shown}]"


def _factor(name, kind, values=None, nondimensional=False):
    sig = signals(kind).get(name)
    return display_unit(name, sig.unit if sig else "", values, nondimensional)[1]


# ---------------------------------------------------------------- what to draw


@dataclass(frozen=True)
class _Flight:
    """One drawable item: a line (Trajectory) and optionally collocation markers."""

    label: str
    traj: object  # Trajectory or None
    solution: object  # Solution or None
    kind: str
    given_problem: object = None  # the problem a caller named for a bare Trajectory

    @property
    def problem(self):
        if self.solution is not None:
            return self.solution.problem
        p = getattr(self.traj, "problem", None)
        return p if hasattr(p, "limits") else self.given_problem

    @property
    def nondimensional(self):
        """Whether the flight's problem is nondimensional (plain numbers on the axes)."""
        return nondimensional(self.problem) if self.problem is not None else False

    def line(self, name):
        """``(time, values)`` of the flown line, SI; None when not available."""
        tr = self.traj
        if tr is None:
            return self.nodes(name, separate_phases=True)
        if name == "pitch":
            if not _planar(self.kind):
                return None
            return tr.time, tr["pitch"]
        if name == "speed":
            return tr.time, tr["speed"] if "speed" in tr.series else tr["V"]
        if name not in tr.series:
            return None
        if name == "alpha":  # undefined at rest (on the pad): not drawn below 1 m/s
            return tr.time, np.where(tr["air_speed"] < _ALPHA_MIN_SPEED, np.nan, tr[name])
        return tr.time, tr[name]

    def nodes(self, name, separate_phases=False):
        """``(time, values)`` at the collocation points (controls at control nodes)."""
        sol = self.solution
        if sol is None:
            return None
        ts, vs = [], []
        for ph in sol.phases:
            got = _phase_series(ph, name, self.kind)
            if got is None:
                return None
            ts.append(got[0])
            vs.append(got[1])
            if separate_phases:
                ts.append([np.nan])
                vs.append([np.nan])
        return np.concatenate(ts), np.concatenate(vs)

    def boundaries(self):
        """``[(time, text)]`` of the events and phase starts, merged when simultaneous.

        An event names its time; a phase start without an event is named by the phase
        (``ignition`` after a coast)."""
        events, starts = [], []
        tr = self.traj
        if tr is not None:
            t0, t1 = float(tr.time[0]), float(tr.time[-1])
            events = [(e.time, _EVENT_TEXT.get(e.name, e.name.replace("_", " ")))
                      for e in tr.events]
            changes = np.flatnonzero(np.diff(tr.phase) != 0) + 1
            names = [tr.phase_names[int(tr.phase[k])] for k in changes]
            prev = [tr.phase_names[int(tr.phase[k - 1])] for k in changes]
            starts = [(float(tr.time[k]), _phase_text(n, p))
                      for k, n, p in zip(changes, names, prev, strict=True)]
        elif self.solution is not None:
            phases = self.solution.phases
            t0, t1 = float(phases[0].time[0]), float(phases[-1].time[-1])
            starts = [(float(ph.time[0]), _phase_text(ph.name, before.name))
                      for before, ph in zip(phases[:-1], phases[1:], strict=True)]
        else:
            return []
        span = max(t1 - t0, 1e-9)

        def inside(t):
            return t0 + 1e-6 * span < t < t1 - 1e-6 * span

        merged = []
        for t, text in sorted(e for e in events if inside(e[0])):
            if merged and t - merged[-1][0] < 0.01 * span:
                if text not in merged[-1][1]:
                    merged[-1] = (merged[-1][0], merged[-1][1] + " / " + text)
            else:
                merged.append((t, text))
        for t, text in starts:
            if inside(t) and all(abs(t - m[0]) >= 0.01 * span for m in merged):
                merged.append((t, text))
        return sorted(merged)


def _phase_text(name, previous=""):
    """Readable name of a phase start: ``gravity_turn_second stage`` -> ``gravity turn
    (second stage)``; a burn after a coast is an ``ignition``."""
    if previous.startswith("coast") and not name.startswith("coast"):
        return "ignition"
    for key in ("gravity_turn", "burn", "coast", "vertical_rise", "pitch_program", "pitch_over"):
        if name.startswith(key):
            rest = name[len(key):].strip("_ ")
            return (key.replace("_", " ") + (f" ({rest})" if rest else "")).strip()
    return name.replace("_", " ")


def _planar(kind):
    """Whether a ``kind`` of model flies in a vertical plane, where alpha is signed and the
    pitch attitude (the model's ``pitch`` output) is drawn."""
    return _model_class(kind).planar


def _model_class(kind):
    from .models.dynamics import default_model

    return type(default_model(kind))


def _phase_series(ph, name, kind):
    if name == "pitch":
        if not _planar(kind):
            return None
        return ph.point_time, ph.outputs["pitch"]
    if name == "speed":
        name = "speed" if "speed" in ph.outputs else "air_speed"
    for t, src in ((ph.point_time, ph.outputs), (ph.point_time, ph.point_states),
                   (ph.control_time, ph.controls)):
        if name in src:
            return t, np.asarray(src[name])
    return None


def _flights(items, labels):
    """Normalize Trajectory / Solution / Comparison arguments into ``_Flight`` objects."""
    from .compare import Comparison, method_text
    from .nlp.optimize import Solution

    expanded = []
    for item in items:
        if isinstance(item, Comparison):
            expanded += [(r.solution, r.label) for r in item.rows]
        elif isinstance(item, (list, tuple)):
            expanded += [(i, None) for i in item]
        else:
            expanded.append((item, None))
    if labels is not None and len(labels) != len(expanded):
        raise ValueError(f"labels: got {len(labels)} labels for {len(expanded)} items")
    out = []
    for i, (item, own) in enumerate(expanded):
        label = labels[i] if labels is not None else own
        if isinstance(item, Solution):
            label = label or f"{item.steering.replace('_', ' ')} ({method_text(item.method)})"
            kind = item.problem.model
            out.append(_Flight(literal(label), item.resimulation, item, kind))
        elif isinstance(item, Trajectory):
            out.append(_Flight(literal(label or f"flight {i + 1}"), item, None, item.model))
        else:
            raise TypeError(f"cannot plot {type(item).__name__}: give Trajectory, Solution or "
                            "Comparison objects")
    return out


def _new_axes(ax, figsize=(6.4, 4.0)):
    if ax is not None:
        return ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig.add_subplot()


def _color(i):
    return f"C{i % 10}"


def _draw(ax, fl, name, color, label=None, factor=None, nodes=True, **style):
    """Line of ``fl``'s series ``name`` and its collocation markers; returns the line."""
    got = fl.line(name)
    if got is None:
        return None
    t, v = got
    f = factor if factor is not None else _factor(name, fl.kind, v, fl.nondimensional)
    kw = {"color": color, "label": label, **style}
    (line,) = ax.plot(t, np.asarray(v) * f, **kw)
    if nodes and fl.solution is not None and fl.traj is not None:
        pts = fl.nodes(name)
        if pts is not None:
            ax.plot(pts[0], pts[1] * f, "o", color=color, ms=2.6, mfc="white", mew=0.8,
                    alpha=0.9, zorder=line.get_zorder() + 0.1)
    return line


def _mark_boundaries(ax, fl, color):
    for t, _ in fl.boundaries():
        ax.axvline(t, color=color, ls=":", lw=0.9, alpha=0.7, zorder=0.5)


def _annotate_boundaries(ax, flights):
    """Name the events and phase starts of all flights once, along the top of ``ax``.

    Names closer than 3 % of the time axis share one label (rotated text needs room).
    """
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    t_end = max(float(np.nanmax(fl.line("m")[0])) for fl in flights)
    marks = sorted({(round(t, 6), text) for fl in flights for t, text in fl.boundaries()})
    groups = []
    for t, text in marks:
        if groups and t - groups[-1][0] < 0.03 * t_end:
            if text not in groups[-1][1]:
                groups[-1][1].append(text)
        else:
            groups.append((t, [text]))
    for t, texts in groups:
        ax.text(t, 0.97, " / ".join(texts) + " ", transform=trans, rotation=90, va="top",
                ha="right", fontsize=7.5, color="0.3", clip_on=True)


def literal(text):
    """``text`` shown as written: a ``$`` in a user's name is not a mathtext formula
    (escapes only unescaped dollars, so it can be applied twice)."""
    return re.sub(r"(?<!\\)\$", r"\\$", str(text))


def _limit(ax, value, factor, text, color="C3"):
    """A horizontal limit line labelled in place, at its left end (early in an ascent q and
    the load factor are low, so the label rarely meets the data)."""
    if value is None or not math.isfinite(value):
        return None
    line = ax.axhline(value * factor, color=color, ls="--", lw=1.1, zorder=0.8)
    ax.annotate(text, xy=(0.0, value * factor), xycoords=("axes fraction", "data"),
                xytext=(4, 3), textcoords="offset points", ha="left", va="bottom",
                fontsize=8, color=color)
    return line


# ---------------------------------------------------------------- dashboard


def dashboard(*items, labels=None, limits=None, losses=False, title=None, figsize=None,
              problem=None, fig=None):
    """A report figure of one or more flights: eight panels (nine with ``losses``).

    Parameters
    ----------
    *items : Trajectory, Solution or Comparison
        Overlaid in colours C0, C1, ... A Solution is its re-flown line plus the
        collocation points as markers; a Comparison contributes every candidate.
    labels : sequence of str, optional
        Legend text per item (default: the steering mode of a Solution, ``flight i``).
    limits : Limits, optional
        Path limits to draw (default: those of the first item that has a problem).
    losses : bool
        Add a velocity-loss bar chart (:func:`plot_losses`) as a last, full-width row.
    title : str, optional
        Figure title (default: the problem name, when known).
    problem : Problem, optional
        The problem of items that do not carry one (a simulated Trajectory): its limits
        and whether its axes are nondimensional (:func:`ascent_opt.models.signals.nondimensional`).
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into (default: a new one).

    Panels: altitude vs downrange distance; speed; flight-path angle gamma and pitch
    attitude theta (the thrust axis); angle of attack; dynamic pressure q with q_max;
    load factor (total, and axial when limited) with its limits; mass; throttle. The
    time panels mark events and phase starts with dotted lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    flights = _flights(items, labels)
    if not flights:
        raise ValueError("dashboard: give at least one Trajectory or Solution")
    if problem is not None:
        flights = [replace(fl, given_problem=problem) for fl in flights]
    problem = next((fl.problem for fl in flights if fl.problem is not None), None)
    limits = limits if limits is not None else (problem.limits if problem else None)
    kind = flights[0].kind
    nrows = 5 if losses else 4
    with rc_context(STYLE):
        fig = fig if fig is not None else Figure(
            figsize=figsize or (11.0, 13.0 if losses else 11.0), layout="constrained")
        gs = fig.add_gridspec(nrows, 2, height_ratios=[1.0] * 4 + ([1.1] if losses else []))
        ax_path = fig.add_subplot(gs[0, 0])
        ax_speed = fig.add_subplot(gs[0, 1])
        time_axes = [ax_speed] + [fig.add_subplot(gs[r, c], sharex=ax_speed)
                                  for r, c in ((1, 0), (1, 1), (2, 0), (2, 1), (3, 0), (3, 1))]
        _, ax_gamma, ax_alpha, ax_q, ax_n, ax_m, ax_eta = time_axes
        nd = flights[0].nondimensional
        mass_unit, mass_factor = _mass_unit(flights, nd)
        t_end = 0.0
        for i, fl in enumerate(flights):
            c = _color(i)
            _path(ax_path, fl, c, label=fl.label)
            _draw(ax_speed, fl, "speed", c)
            _draw(ax_gamma, fl, "flight_path_angle", c)
            _draw(ax_gamma, fl, "pitch", c, ls="--", lw=1.1, nodes=False)
            _draw(ax_alpha, fl, "alpha", c)
            _draw(ax_q, fl, "dynamic_pressure", c)
            _draw(ax_n, fl, "load_factor", c)
            if limits is not None and math.isfinite(limits.max_axial_load_factor):
                _draw(ax_n, fl, "load_factor_axial", c, ls="--", lw=1.1, nodes=False)
            _draw(ax_m, fl, "m", c, factor=mass_factor)
            _draw(ax_eta, fl, "throttle", c)
            for ax in time_axes:
                _mark_boundaries(ax, fl, c)
            t = fl.line("m")[0]
            t_end = max(t_end, float(np.nanmax(t)))

        _annotate_boundaries(ax_speed, flights)
        ax_path.set_title("Trajectory" if ax_path.get_xlabel().startswith("Downrange")
                          else "Altitude")
        ax_speed.set_title("Speed")
        ax_alpha.set_title("Angle of attack")
        ax_q.set_title("Dynamic pressure")
        ax_m.set_title("Mass")
        ax_eta.set_title("Throttle")
        ax_speed.set_ylabel(axis_label(_model_class(kind).speed_series, kind,
                                       nondimensional=nd))
        ax_gamma.set_ylabel(f"Angle [{display_unit('flight_path_angle', 'rad')[0]}]")
        ax_alpha.set_ylabel(axis_label("alpha", kind, nondimensional=nd))
        ax_q.set_ylabel(axis_label("dynamic_pressure", kind, nondimensional=nd))
        ax_n.set_ylabel(f"Load factor [{display_unit('load_factor', '-')[0]}]")
        ax_m.set_ylabel(f"{signals(kind)['m'].label.capitalize()} [{mass_unit}]"
                        if not mass_unit.startswith("nondim") else
                        f"{signals(kind)['m'].label.capitalize()} ({mass_unit})")
        ax_eta.set_ylabel(axis_label("throttle", kind))
        ax_eta.set_ylim(-0.05, 1.08)
        for ax in (ax_m, ax_eta):
            ax.set_xlabel(axis_label("time", kind, nondimensional=nd))
        ax_speed.set_xlim(0.0, t_end * 1.01 if t_end > 0 else 1.0)
        ax_q.set_ylim(bottom=0.0)
        ax_n.set_ylim(bottom=0.0)
        ax_m.set_ylim(bottom=0.0)
        lo, hi = ax_alpha.get_ylim()  # a gravity turn's alpha = 0: show +-1 deg, not +-0.05
        ax_alpha.set_ylim(min(lo, -1.0), max(hi, 1.0))

        if _planar(kind):
            ax_gamma.set_title("Flight-path angle γ (solid) and pitch θ = γ + α (dashed)")
        else:
            ax_gamma.set_title("Flight-path angle γ (air-relative)")
        axial = limits is not None and math.isfinite(limits.max_axial_load_factor)
        ax_n.set_title("Load factor (solid: total, dashed: axial)" if axial else "Load factor")
        panels = {"dynamic_pressure": ax_q, "load_factor": ax_n, "load_factor_axial": ax_n}
        for pl in active(limits) if limits is not None else ():
            if pl.output in panels:
                value = pl.value(limits)
                unit, f = display_unit(pl.output, signals(kind)[pl.output].unit,
                                       nondimensional=nd)
                _limit(panels[pl.output], value, f,
                       f"{pl.short} = {value * f:g} {unit_text(unit)}".rstrip(),
                       color="C1" if pl.output == "load_factor_axial" else "C3")
        for ax in (ax_q, ax_n):  # keep the limit lines and their labels inside
            tops = [ax.get_ylim()[1]] + [max(line.get_ydata()) for line in ax.get_lines()
                                         if line.get_linestyle() == "--"
                                         and len(line.get_xdata()) == 2]
            ax.set_ylim(0.0, 1.1 * max(tops))

        handles = [Line2D([], [], color=_color(i), label=fl.label) for i, fl in enumerate(flights)]
        if any(fl.solution is not None and fl.traj is not None for fl in flights):
            handles += [Line2D([], [], color="0.3", label="re-flown by CVODES"),
                        Line2D([], [], color="0.3", ls="", marker="o", ms=3.5, mfc="white",
                               label="collocation points")]
        handles.append(Line2D([], [], color="0.3", ls=":", lw=0.9,
                              label="events / phase starts"))
        fig.legend(handles=handles, loc="outside lower center",
                   ncols=len(handles) if len(handles) <= 6 else math.ceil(len(handles) / 2),
                   frameon=False)
        if losses:
            plot_losses(*[fl.solution if fl.solution is not None else fl.traj
                          for fl in flights], labels=[fl.label for fl in flights],
                        ax=fig.add_subplot(gs[4, :]))
        text = title if title is not None else (problem.name if problem is not None else None)
        if text:
            fig.suptitle(literal(text), fontsize=12, fontweight="bold")
    return fig


def _mass_unit(flights, nd=False):
    """``(unit, factor)`` of the mass panel: t when a flight reaches 10 t, else kg."""
    peak = max(float(np.nanmax(fl.line("m")[1])) for fl in flights)
    return display_unit("m", "kg", values=[peak], nondimensional=nd)


def _path(ax, fl, color, label=None):
    """Altitude against downrange distance (flat), else against time."""
    got_r = fl.line("range")
    got_h = fl.line("altitude")
    nd = fl.nondimensional
    fr, fh = (_factor(n, fl.kind, nondimensional=nd) for n in ("range", "altitude"))
    if got_r is not None and got_h is not None:
        ax.plot(got_r[1] * fr, got_h[1] * fh, color=color, label=label)
        if fl.solution is not None and fl.traj is not None:
            r, h = fl.nodes("range"), fl.nodes("altitude")
            if r is not None and h is not None:
                ax.plot(r[1] * fr, h[1] * fh, "o", color=color, ms=2.6, mfc="white",
                        mew=0.8, alpha=0.9)
        ax.set_xlabel(axis_label("range", fl.kind, nondimensional=nd))
    else:
        _draw(ax, fl, "altitude", color, label=label)
        ax.set_xlabel(axis_label("time", fl.kind, nondimensional=nd))
    ax.set_ylabel(axis_label("altitude", fl.kind, nondimensional=nd))
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.set_xlim(left=min(0.0, ax.get_xlim()[0]))


# ---------------------------------------------------------------- loss budget


def _budget(item):
    if isinstance(item, LossBudget):
        return item
    budget = getattr(item, "losses", None)
    if isinstance(budget, LossBudget):
        return budget
    if isinstance(budget, dict):  # a ComparisonRow
        return LossBudget(**{k: budget[k] for k in ("ideal", "gravity", "drag", "steering",
                                                    "rotation", "achieved")})
    raise TypeError(f"no loss budget in {type(item).__name__}")


def plot_losses(*items, labels=None, ax=None, **style):
    """Grouped bars of the velocity-loss budget: gravity, drag, steering and total (m/s).

    ``items`` are Trajectory, Solution, LossBudget objects or a Comparison; each bar is
    labelled with its value and the legend gives each item's ideal delta-V.
    """
    from .compare import Comparison

    flat_items, own = [], []
    for item in items:
        if isinstance(item, Comparison):
            flat_items += list(item.rows)
            own += [r.label for r in item.rows]
        else:
            flat_items.append(item)
            own.append(None)
    if labels is not None and len(labels) != len(flat_items):
        raise ValueError(f"labels: got {len(labels)} labels for {len(flat_items)} items")
    budgets = [_budget(i) for i in flat_items]
    names = [labels[k] if labels is not None else (own[k] or f"flight {k + 1}")
             for k in range(len(flat_items))]
    groups = ("gravity", "drag", "steering", "total loss")
    with rc_context(STYLE):
        ax = _new_axes(ax, (7.0, 4.2))
        n = len(budgets)
        width = 0.8 / max(n, 1)
        x = np.arange(len(groups))
        for k, (b, name) in enumerate(zip(budgets, names, strict=True)):
            values = [b.gravity, b.drag, b.steering, b.total_loss]
            kw = {"color": _color(k), **style}
            bars = ax.bar(x - 0.4 + width * (k + 0.5), values, width * 0.92,
                          label=f"{name} (ideal ΔV {b.ideal:.0f} m/s)", **kw)
            ax.bar_label(bars, fmt="%.0f", padding=2, fontsize=8)
        ax.set_xticks(x, [g.capitalize() if g != "total loss" else "Total" for g in groups])
        ax.set_ylabel("Velocity loss [m/s]")
        ax.set_title("Velocity-loss budget")
        ax.grid(axis="x", visible=False)
        top = max((max(b.gravity, b.drag, b.steering, b.total_loss) for b in budgets),
                  default=1.0)
        ax.set_ylim(0.0, 1.3 * top if top > 0 else 1.0)
        ax.legend(loc="upper center", ncols=min(n, 2))
    return ax


# ---------------------------------------------------------------- the lecture's plots


def _history(items, labels, ax, name, title, ylabel=None, **style):
    flights = _flights(items, labels)
    with rc_context(STYLE):
        ax = _new_axes(ax)
        for i, fl in enumerate(flights):
            _draw(ax, fl, name, style.pop("color", None) or _color(i), label=fl.label, **style)
            _mark_boundaries(ax, fl, _color(i))
        if flights:
            _annotate_boundaries(ax, flights)
        kind = flights[0].kind if flights else "flat"
        nd = flights[0].nondimensional if flights else False
        ax.set_xlabel(axis_label("time", kind, nondimensional=nd))
        ax.set_ylabel(ylabel or axis_label(name, kind, nondimensional=nd))
        ax.set_title(title)
        ax.set_xlim(left=0.0)
        if flights:
            ax.legend()
    return ax


def plot_velocity_history(*items, labels=None, ax=None, ideal=False, **style):
    """Speed against time (lecture: "Effects of gravity and drag on the velocity vector").

    ``ideal=True`` adds, dashed, the speed the rocket alone would give: initial speed plus
    the cumulative ideal delta-V int T/m dt (the lecture's red line, "velocity due to
    rocket alone"); the gap to the solid line is the accumulated gravity, drag and steering
    loss.
    """
    ax = _history(items, labels, ax, "speed", "Speed", **style)
    if ideal:
        with rc_context(STYLE):
            for i, fl in enumerate(_flights(items, labels)):
                got = fl.line(LOSS_SERIES[0])
                if got is None:
                    continue
                v0 = fl.line("speed")[1][0]
                ax.plot(got[0], v0 + got[1], color=_color(i), ls="--", lw=1.1,
                        label=f"{fl.label}: rocket alone")
            ax.legend()
    return ax


def plot_flight_path_angle_history(*items, labels=None, ax=None, **style):
    """Flight-path angle gamma (deg) against time: the gravity turn's "strong curvature of
    the flight path" (lecture slide "Effects of gravity and drag on the velocity vector")."""
    return _history(items, labels, ax, "flight_path_angle", "Flight-path angle", **style)


def plot_drag_loss_vs_thrust_to_weight(tw_values, drag_parameter=2e-4, stop_altitude=80e3,
                                       ax=None, gravity=True, reference=True, **style):
    """Vertical-launch drag loss (and gravity loss) against thrust-to-weight ratio.

    Each point is a simulated vertical launch (:func:`ascent_opt.compare.vertical_launch`:
    flat earth, constant mass and T/W, exponential atmosphere, to ``stop_altitude``).

    Parameters
    ----------
    tw_values : sequence of float or LossSweep
        T/W values to fly, or an already computed :func:`ascent_opt.compare.loss_sweep`.
    drag_parameter : float or sequence of float
        C_D S / m (m^2/kg); one curve per value.
    gravity : bool
        Also draw the gravity loss (dashed): higher T/W trades gravity loss for drag loss.
    reference : bool
        Mark Stengel's table (336 / 474 / 581 m/s at T/W 2 / 3 / 4, C_D S / m = 0.0002,
        80 km) when it applies.
    """
    from .compare import LECTURE_DRAG_LOSS, LossSweep, loss_sweep

    sweep = tw_values if isinstance(tw_values, LossSweep) else loss_sweep(
        tw_values, np.atleast_1d(drag_parameter), stop_altitude)
    several = sweep.drag_parameter.size > 1
    with rc_context(STYLE):
        ax = _new_axes(ax, (8.6, 4.4) if several else (6.4, 4.0))
        tw = sweep.thrust_to_weight
        handles = []
        for i, k in enumerate(sweep.drag_parameter):
            c = _color(i)
            (h,) = ax.plot(tw, sweep.drag[i], "o-", color=c, ms=4,
                           label=f"C_D S/m = {k:g} m²/kg" if several else "drag loss", **style)
            handles.append(h)
            if gravity:
                (g,) = ax.plot(tw, sweep.gravity[i], "s--", color=c, ms=3.5, lw=1.1, alpha=0.8,
                               label="gravity loss")
                if not several:
                    handles.append(g)
        if several:
            handles += [Line2D([], [], color="0.3", marker="o", ms=4, label="drag loss")]
            if gravity:
                handles.append(Line2D([], [], color="0.3", marker="s", ms=3.5, ls="--",
                                      lw=1.1, label="gravity loss"))
        if reference and np.any(np.isclose(sweep.drag_parameter, 2e-4)) and math.isclose(
                sweep.stop_altitude, 80e3):
            ref_tw, ref_loss = zip(*sorted(LECTURE_DRAG_LOSS.items()), strict=True)
            (r,) = ax.plot(ref_tw, ref_loss, "kx", ms=8, mew=1.8, ls="",
                           label="Stengel MAE 342 (drag loss,\nC_D S/m = 0.0002 m²/kg)")
            handles.append(r)
        ax.set_xlabel("Thrust-to-weight ratio T/W [-]")
        ax.set_ylabel("Velocity loss [m/s]")
        suffix = "" if several else f", C_D S/m = {sweep.drag_parameter[0]:g} m²/kg"
        ax.set_title(f"Vertical launch to {sweep.stop_altitude / 1e3:g} km, constant T/W{suffix}")
        ax.set_ylim(bottom=0.0)
        if several:
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        else:
            ax.legend(handles=handles, loc="best")
    return ax


# ---------------------------------------------------------------- the problem's inputs


def plot_problem(problem, fig=None):
    """The inputs of ``problem`` as a Figure (``fig``, an empty one, or a new one): C_D(Mach)
    and thrust(altitude) per stage, air density and speed of sound against altitude (the
    models the flight will use)."""
    from .models.aero import drag_coefficient_model
    from .models.propulsion import thrust

    h = np.linspace(0.0, 100e3, 401)
    with rc_context(STYLE):
        fig = fig if fig is not None else Figure(figsize=(11.0, 7.5), layout="constrained")
        (ax_cd, ax_t), (ax_rho, ax_a) = fig.subplots(2, 2)
        mach = np.linspace(0.0, 6.0, 601)
        for k, stage in enumerate(problem.vehicle.stages):
            c, name = _color(k), literal(stage.name)  # a user's name, never mathtext
            cd_of = drag_coefficient_model(stage.drag_coefficient)
            cd = np.array([float(cd_of(m)) for m in mach])
            ax_cd.plot(mach, cd, color=c, label=name, lw=1.6 + 1.2 * (k == 0))
            if not np.isscalar(stage.drag_coefficient):
                tab = np.asarray(stage.drag_coefficient, float)
                ax_cd.plot(tab[:, 0], tab[:, 1], "o", color=c, ms=5, mfc="white",
                           label=f"{name}: table")
            negative = mach[cd < 0]
            if negative.size:
                ax_cd.text(0.98, 0.04 + 0.08 * k, f"{name}: C_D < 0 for Mach "
                           f"{negative[0]:.2f}-{negative[-1]:.2f}", transform=ax_cd.transAxes,
                           ha="right", color="C3", fontweight="bold")
            p_amb = np.asarray(problem.atmosphere.pressure(h), float).ravel()
            ax_t.plot(h * 1e-3, np.asarray(thrust(1.0, stage.thrust_vac, stage.exit_area, p_amb),
                                           float).ravel() * 1e-3, color=c, label=name)
        ax_cd.axhline(0.0, color="0.3", lw=0.8)
        if problem.atmosphere.has_air:
            ax_rho.semilogy(h * 1e-3, np.asarray(problem.atmosphere.density(h), float).ravel())
        else:  # nothing to draw on a log axis: say so
            ax_rho.text(0.5, 0.5, "vacuum (model = 'none')", ha="center", va="center",
                        transform=ax_rho.transAxes)
        ax_a.plot(h * 1e-3, np.asarray(problem.atmosphere.speed_of_sound(h), float).ravel())
        ax_cd.set(title="Drag coefficient (as the model evaluates it)", xlabel=axis_label("mach"),
                  ylabel="C_D [-]")
        ax_t.set(title="Full-throttle thrust", xlabel="Altitude [km]",
                 ylabel=axis_label("thrust").replace("[N]", "[kN]"))
        ax_rho.set(title=f"Atmosphere ({problem.atmosphere.model})", xlabel="Altitude [km]",
                   ylabel=axis_label("density"))
        ax_a.set(title="Speed of sound", xlabel="Altitude [km]", ylabel="Speed of sound [m/s]")
        ax_t.set_ylim(bottom=0.0)
        for ax in (ax_cd, ax_t):
            ax.legend(loc="upper right")
        fig.suptitle(literal(f"{problem.name}: model inputs"), fontsize=12, fontweight="bold")
    return fig


# ---------------------------------------------------------------- wind loads (ascent_opt.loads)

#: The jet-stream band (m) shaded on the wind panel: its magnitude typically peaks at 10-15 km
#: (Stengel, MAE 342).
JET_STREAM_BAND = (10e3, 15e3)

_QA_UNIT, _QA_FACTOR = display_unit("q_alpha", "Pa rad")  # Pa rad -> kPa deg
_NOMINAL_COLOR = "0.2"


def _wind_key(wind):
    """What a wind profile's scalar speed depends on: a DesignWind's fields other than its
    name and direction; a MeasuredWind's table of (altitude, |wind|)."""
    from dataclasses import fields as dc_fields

    from .models.winds import DesignWind

    if isinstance(wind, DesignWind):
        return ("design",) + tuple(getattr(wind, f.name) for f in dc_fields(wind)
                                   if f.name not in ("name", "direction"))
    return ("table", wind.name) + tuple((h, math.hypot(e, n)) for h, e, n in wind.table)


def _wind_groups(winds):
    """``[(label, wind)]``: one entry per distinct speed profile, in first-seen order,
    labelled by its name, or for the same design profile blown in several directions by the
    design's name with the directions listed."""
    from .models.winds import DesignWind

    groups = {}
    for w in winds:
        groups.setdefault(_wind_key(w), []).append(w)
    out = []
    for members in groups.values():
        first = members[0]
        names = list(dict.fromkeys(w.name for w in members))
        if len(names) == 1:
            label = names[0]
        elif isinstance(first, DesignWind) and all(w.name == w._default_name() for w in members):
            steady = ", steady" if first.gust_amplitude == 0 else ""
            dirs = ", ".join(dict.fromkeys(w.direction.replace("_", " ") for w in members))
            label = f"{float(first.percentile):g} % jet stream{steady} ({dirs})"
        else:
            label = " / ".join(names)
        out.append((label, first))
    return out


def _wind_top(wind):
    tops = [getattr(wind, "top", None)] + [r[0] for r in getattr(wind, "table", ())[-1:]]
    return max(float(t) for t in tops if t is not None)


def _flight_marks(flight):
    """``[(altitude m, text)]`` of the flight's max q, Mach 1 and max drag (first reached)."""
    h, t = np.asarray(flight["altitude"]), np.asarray(flight.time)
    marks = []
    for name, text in (("dynamic_pressure", "max q"), ("drag", "max drag")):
        if name in flight.series:
            v = np.asarray(flight[name])
            if np.any(np.isfinite(v)) and np.nanmax(v) > 0:
                k = int(np.nanargmax(v))
                marks.append((float(h[k]), f"{text} ({t[k]:.0f} s)"))
    if "mach" in flight.series:
        mach = np.asarray(flight["mach"])
        above = np.flatnonzero(mach >= 1.0)
        if above.size and above[0] > 0:
            k = int(above[0])
            f = (1.0 - mach[k - 1]) / (mach[k] - mach[k - 1])
            marks.append((float(h[k - 1] + f * (h[k] - h[k - 1])),
                          f"Mach 1 ({t[k - 1] + f * (t[k] - t[k - 1]):.0f} s)"))
    return sorted(marks)


def plot_winds(winds, ax=None, top=None, flight=None, **style):
    """Design (and measured) wind profiles: scalar wind speed against altitude.

    Parameters
    ----------
    winds : sequence of DesignWind or MeasuredWind
        Profiles that differ only by their direction (head, tail, cross) are one line,
        labelled by the design's name and the directions.
    top : float, optional
        Highest altitude drawn (m); default: the highest profile's top (its last row).
    flight : Trajectory, optional
        Marks the altitudes of its max q, Mach 1 and max drag (dotted, grey): a launcher
        meets them near the jet stream.

    Notes
    -----
    The jet stream's band, 10-15 km, is shaded (:data:`JET_STREAM_BAND`).
    """
    groups = _wind_groups(winds)
    with rc_context(STYLE):
        ax = _new_axes(ax, (5.0, 4.4))
        h_top = float(top) if top is not None else max(
            [_wind_top(w) for _, w in groups] or [JET_STREAM_BAND[1] * 2])
        lo, hi = JET_STREAM_BAND
        ax.axhspan(lo * 1e-3, hi * 1e-3, color="C0", alpha=0.08, lw=0, zorder=0.3,
                   label=f"jet stream, {lo * 1e-3:g}-{hi * 1e-3:g} km")
        for i, (label, w) in enumerate(groups):
            rows = [r[0] for r in w.rows(0.0)]
            h = np.union1d(np.linspace(0.0, h_top, 601), [r for r in rows if 0 <= r <= h_top])
            ax.plot(np.asarray(w.speed(h), dtype=float), h * 1e-3,
                    **{"color": _color(i), "label": literal(label), **style})
        if flight is not None:
            trans = blended_transform_factory(ax.transAxes, ax.transData)
            merged = []  # marks closer than 3 % of the axis share one label
            for h, text in _flight_marks(flight):
                if merged and h - merged[-1][0] < 0.03 * h_top:
                    merged[-1] = (merged[-1][0], f"{merged[-1][1]} / {text}")
                else:
                    merged.append((h, text))
            for h, text in merged:
                if h <= h_top:
                    ax.axhline(h * 1e-3, color="0.4", ls=":", lw=0.9, zorder=0.5)
                    ax.text(0.99, h * 1e-3, text, transform=trans, ha="right", va="bottom",
                            fontsize=7.5, color="0.3")
        if not groups:
            ax.text(0.5, 0.5, "no wind cases", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("Wind speed [m/s]")
        ax.set_ylabel(axis_label("altitude"))
        ax.set_title("Design winds")
        ax.set_ylim(0.0, h_top * 1e-3)
        ax.set_xlim(left=0.0)
        ax.legend(loc="upper right")
    return ax


def _loads_lines(report):
    """``[(CaseLoads, colour, label)]``: the nominal (grey) then the cases (C0, C1, ...)."""
    out = [(report.nominal, _NOMINAL_COLOR, "nominal (no wind)")]
    return out + [(c, _color(i), literal(c.name)) for i, c in enumerate(report.cases)]


def _air_time(report):
    """End of the time axis of the loads panels (s): where the last flight leaves the air
    (q below ``loads.AIRBORNE`` of its max), plus 10 %."""
    from .loads import AIRBORNE

    end = 0.0
    for c, _, _ in _loads_lines(report):
        q = np.asarray(c["dynamic_pressure"])
        t = np.asarray(c["time"])
        where = np.flatnonzero(q > AIRBORNE * np.max(q)) if q.size and np.max(q) > 0 else []
        end = max(end, float(t[where[-1]]) if len(where) else float(t[-1]))
    return 1.1 * end if end > 0 else 1.0


def _loads_history(report, ax, key, factor, ylabel, title, magnitude=False):
    with rc_context(STYLE):
        ax = _new_axes(ax)
        for i, (c, color, label) in enumerate(_loads_lines(report)):  # 0: the nominal
            v = np.asarray(c[key], dtype=float) * factor
            ax.plot(c["time"], np.abs(v) if magnitude else v, color=color, label=label,
                    lw=1.2 if i == 0 else None,
                    ls="-." if i > 0 and i % 2 == 0 else "-")  # mirrored cases (cross left
            #                       and right) coincide: every other case dash-dotted
        ax.set_xlabel(axis_label("time"))
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.set_xlim(0.0, _air_time(report))
        ax.legend(loc="upper right")
    return ax


def plot_q_alpha(report, ax=None):
    """|q alpha| (kPa deg) against time of the nominal and each wind case of a
    :class:`~ascent_opt.loads.LoadsReport`, with the problem's ``limits.max_q_alpha`` when
    finite (the industry's structural-load indicator)."""
    ax = _loads_history(report, ax, "q_alpha", _QA_FACTOR, f"|q·α| [{_QA_UNIT.replace(' ', '·')}]",
                        "Wind load q·α", magnitude=True)
    limit = float(report.problem.limits.max_q_alpha)  # Pa deg
    with rc_context(STYLE):
        if math.isfinite(limit):
            _limit(ax, limit, 1e-3, f"max q·α = {limit * 1e-3:g} kPa·deg")
        ax.set_ylim(0.0, 1.1 * max([ax.get_ylim()[1]] + ([limit * 1e-3] if math.isfinite(limit)
                                                          else [])))
    return ax


def plot_alpha(report, ax=None):
    """Angle of attack to the air flow (deg) against time, where the air loads the vehicle
    (``alpha_in_air``: 0 while q is below 1 % of its max, e.g. on the pad), the total angle
    (sideslip included) in a cross wind."""
    ax = _loads_history(report, ax, "alpha_in_air", math.degrees(1.0),
                        axis_label("alpha"), "Angle of attack in the wind")
    with rc_context(STYLE):
        lo, hi = ax.get_ylim()
        ax.set_ylim(min(lo, -1.0), max(hi, 1.0))
    return ax


def _untrimmable(case):
    """Times (s) where the case has airframe data but the engine cannot trim it."""
    has = np.isfinite(np.asarray(case["M_alpha"], dtype=float))
    return np.asarray(case["time"])[has & ~np.isfinite(np.asarray(case["trim"], dtype=float))]


def plot_trim(report, ax=None):
    """|Trim gimbal angle| (deg) against time of each flight: the engine deflection that
    balances the aerodynamic moment, with the gimbal range (``report.max_gimbal_angle``)
    when given and the budget's total (dotted). Times the engine cannot trim are shaded."""
    ax = _loads_history(report, ax, "trim", math.degrees(1.0), "|Trim gimbal angle| [deg]",
                        "Trim gimbal angle", magnitude=True)
    with rc_context(STYLE):
        for c, color, _ in _loads_lines(report):
            t = _untrimmable(c)
            if t.size:
                ax.axvspan(float(t[0]), float(t[-1]), color=color, alpha=0.15, lw=0)
                ax.text(float(t[0]), 0.5, " cannot trim", transform=blended_transform_factory(
                    ax.transData, ax.transAxes), rotation=90, va="center", fontsize=8,
                    color="C3")
        total = float(report.budget.total)
        tops = [ax.get_ylim()[1], total]
        ax.axhline(total, color="C1", ls=":", lw=1.1, zorder=0.8)
        ax.annotate(f"budget total {total:.2f}°", xy=(1.0, total),
                    xycoords=("axes fraction", "data"), xytext=(-4, 3),
                    textcoords="offset points", ha="right", va="bottom", fontsize=8, color="C1")
        gimbal = float(report.max_gimbal_angle)
        if math.isfinite(gimbal):
            _limit(ax, gimbal, 1.0, f"gimbal range {gimbal:g}°")
            tops.append(gimbal)
        ax.set_ylim(0.0, 1.15 * max(tops))
    return ax


def _percent(report):
    """The verdict's q threshold as a percentage of the nominal's max q (``"1 %"``)."""
    q = float(np.max(report.nominal["dynamic_pressure"]))
    return f"{100.0 * report.stability.min_q / q:.3g} %" if q > 0 else "0 %"


def plot_static_margin(report, ax=None):
    """Static margin (calibers) of the nominal against time: (x_cg - x_cp) / d, positive
    statically stable, negative unstable (the centre of pressure ahead of the centre of
    gravity: "thrust-vector feedback control normally required"); the minimum marked. The
    verdict judges it where q exceeds 1 % of its max (solid); below, on the pad, dotted."""
    nom = report.nominal
    with rc_context(STYLE):
        ax = _new_axes(ax)
        sm = np.asarray(nom["static_margin"], dtype=float)
        judged = np.asarray(nom["dynamic_pressure"]) > report.stability.min_q
        ax.plot(nom["time"], np.where(judged, sm, np.nan), color=_NOMINAL_COLOR,
                label="nominal")
        if not np.all(judged | ~np.isfinite(sm)):  # on the pad: neither stable nor unstable
            ax.plot(nom["time"], np.where(judged, np.nan, sm), color=_NOMINAL_COLOR, ls=":",
                    lw=1.0, label=f"nominal, q < {_percent(report)} of max q")
        ax.axhline(0.0, color="0.3", lw=0.9, zorder=0.8)
        ax.annotate("neutral", xy=(1.0, 0.0), xycoords=("axes fraction", "data"),
                    xytext=(-4, 3), textcoords="offset points", ha="right", va="bottom",
                    fontsize=8, color="0.3")
        finite_sm = sm[np.isfinite(sm)]
        lo = min(float(np.min(finite_sm)) if finite_sm.size else -1.0, -0.5)
        hi = max(float(np.max(finite_sm)) if finite_sm.size else 1.0, 0.5)
        pad = 0.15 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
        ax.axhspan(lo - pad, 0.0, color="C3", alpha=0.06, lw=0, zorder=0.2)
        ax.text(0.02, 0.03, "unstable: centre of pressure ahead of the cg", color="C3",
                transform=ax.transAxes, fontsize=8, ha="left", va="bottom")
        ax.text(0.02, 0.97, "stable", color="C2", transform=ax.transAxes, fontsize=8,
                ha="left", va="top")
        stab = report.stability
        ax.plot([stab.min_static_margin_time], [stab.min_static_margin], "v", color="C3",
                ms=6, label=f"min {stab.min_static_margin:.2f} cal at "
                f"{stab.min_static_margin_time:.0f} s")
        doubling = stab.worst.time_to_double
        if math.isfinite(doubling):
            ax.plot([], [], " ", label=f"time to double {doubling:.2f} s "
                    f"(t = {stab.worst.time:.0f} s)")
        ax.set_xlabel(axis_label("time"))
        ax.set_ylabel("Static margin [calibers]")
        ax.set_title(f"Static margin: {stab.static}")
        ax.set_xlim(0.0, _air_time(report))
        ax.legend(loc="best")  # clear of the curve, which may end anywhere on the right
    return ax


def plot_poles(report, ax=None):
    """Poles (1/s) of the rigid-body pitch dynamics in the complex plane: open loop where
    the nominal is most unstable (``report.stability.worst``: a real pole in the right
    half-plane, ln 2 / s its time to double), and closed by the attitude loop
    (``report.loop``) at the nominal's max q and where the worst case meets its max q alpha."""
    from .stability import AttitudeLoop

    worst = report.stability.worst
    open_loop = AttitudeLoop(0.0, 0.0).poles(worst)
    with rc_context(STYLE):
        ax = _new_axes(ax, (5.0, 4.2))
        ax.axvline(0.0, color="0.3", lw=0.9, zorder=0.8)
        sets = ((open_loop, "o", "C3", f"open loop, t = {worst.time:.0f} s"),
                (report.poles_max_q, "x", "C0", "closed loop at max q"),
                (report.poles_worst, "+", "C1", f"closed loop, {literal(report.worst_case)}"))
        for z, marker, color, label in sets:
            z = np.atleast_1d(z)
            ax.plot(np.real(z), np.imag(z), marker, color=color, ms=9, mew=1.8, ls="",
                    mfc="none", label=label)
        reach = max(float(np.max(np.abs(np.atleast_1d(z)))) for z, *_ in sets)
        ax.set_xlim(-1.3 * reach, 1.3 * reach)
        ax.set_ylim(-1.3 * reach, 2.4 * reach)  # the legend above the poles
        ax.axvspan(0.0, 1.3 * reach, color="C3", alpha=0.06, lw=0, zorder=0.2)
        ax.text(0.98, 0.03, "unstable", color="C3", transform=ax.transAxes, ha="right",
                fontsize=8)
        doubling = worst.time_to_double
        if math.isfinite(doubling):
            ax.plot([], [], " ", label=f"open loop doubles in {doubling:.2f} s")
        ax.set_xlabel("Real part [1/s]")
        ax.set_ylabel("Imaginary part [rad/s]")
        ax.set_title(f"Attitude loop: K_p = {report.loop.Kp:.2f}, K_d = {report.loop.Kd:.2f} s")
        ax.legend(loc="upper left")
    return ax


def plot_gust_response(report, ax=None):
    """The attitude loop's response to the design gust (``report.gust``): the gust's angle
    of attack, the attitude error and the gimbal angle (deg) against flight time, with the
    coefficients frozen where the case meets its gust (:mod:`ascent_opt.stability`)."""
    g = report.gust
    with rc_context(STYLE):
        ax = _new_axes(ax)
        if not g.get("case"):
            ax.text(0.5, 0.5, "no gust in the wind cases", ha="center", va="center",
                    transform=ax.transAxes)
        else:
            t = np.asarray(g["time"])
            ax.plot(t, np.degrees(g["gust_alpha"]), color="0.5", ls="--", lw=1.1,
                    label="gust angle of attack")
            ax.plot(t, np.degrees(g["error"]), color="C0", label="attitude error")
            ax.plot(t, np.degrees(g["delta"]), color="C3", label="gimbal angle")
            ax.set_xlim(float(t[0]), float(t[-1]))
        ax.axhline(0.0, color="0.3", lw=0.8, zorder=0.8)
        ax.set_xlabel(axis_label("time"))
        ax.set_ylabel("Angle [deg]")
        where = f": {literal(g['case'])}" if g.get("case") else ""
        ax.set_title(f"Gust response{where}")
        if g.get("case"):
            ax.legend(loc="upper right")
    return ax


_BUDGET_COLORS = ("C0", "C1", "C1", "C1", "0.6", "C3")  # steady, random x3, apart, total


def plot_budget(budget, ax=None, limit=None):
    """The thrust-vector budget (lecture table, NASA TN D-4662) as horizontal bars (deg):
    steady winds, the three random 3-sigma items, the pitch program (hatched: listed apart,
    not in the total) and the total = steady + rss(random).

    Parameters
    ----------
    budget : TVCBudget
        E.g. ``report.budget`` or ``ascent_opt.tvc.LECTURE_BUDGETS["Apollo"]``.
    limit : float, optional
        The gimbal range (deg), drawn as a vertical line when finite.
    """
    rows = budget.rows()
    with rc_context(STYLE):
        ax = _new_axes(ax, (6.4, 3.6))
        y = np.arange(len(rows))
        bars = ax.barh(y, [v for _, v in rows], height=0.62,
                       color=[_BUDGET_COLORS[min(k, len(_BUDGET_COLORS) - 1)]
                              for k in range(len(rows))])
        for bar, (item, _) in zip(bars, rows, strict=True):
            if "apart" in item:
                bar.set_hatch("///")
                bar.set_edgecolor("0.35")
        ax.bar_label(bars, fmt="%.2f°", padding=3, fontsize=8)
        ax.set_yticks(y, [item[:1].upper() + item[1:] for item, _ in rows])
        ax.invert_yaxis()
        ax.set_xlabel("Gimbal angle [deg]")
        ax.set_title(f"Thrust-vector budget: {budget.steady_winds:.2f}° + "
                     f"rss {budget.random:.2f}° = {budget.total:.2f}°")
        ax.grid(axis="y", visible=False)
        right = max(v for _, v in rows)
        if limit is not None and math.isfinite(limit):
            ax.axvline(limit, color="C3", ls="--", lw=1.1, zorder=0.8)
            ax.annotate(f"gimbal range {limit:g}°", xy=(limit, 1.0),
                        xycoords=("data", "axes fraction"), xytext=(-3, -3),
                        textcoords="offset points", ha="right", va="top", fontsize=8,
                        color="C3")
            right = max(right, limit)
        ax.set_xlim(0.0, 1.2 * right if right > 0 else 1.0)
    return ax


def loads_dashboard(report, title=None, figsize=None, fig=None):
    """The loads analysis of a :class:`~ascent_opt.loads.LoadsReport` as a 2 x 3 Figure:
    the design winds (with the nominal's max q, Mach 1 and max drag altitudes), q alpha,
    angle of attack, trim gimbal angle, static margin and the thrust-vector budget.

    ``title`` is the figure's heading; default: the problem's name and the report's
    verdict (``report.verdict``: flyable or not with its gimbal range, or no range given).
    ``fig``: an empty figure to draw into (default: a new one).
    """
    with rc_context(STYLE):
        fig = fig if fig is not None else Figure(figsize=figsize or (16.0, 9.0),
                                                 layout="constrained")
        (ax_w, ax_qa, ax_a), (ax_trim, ax_sm, ax_b) = fig.subplots(2, 3)
        winds = [c.wind for c in report.cases if c.wind is not None]
        tops = [_wind_top(w) for w in winds]
        plot_winds(winds, ax=ax_w, top=max(tops) if tops else None,
                   flight=report.nominal.flight)
        plot_q_alpha(report, ax=ax_qa)
        plot_alpha(report, ax=ax_a)
        plot_trim(report, ax=ax_trim)
        plot_static_margin(report, ax=ax_sm)
        plot_budget(report.budget, ax=ax_b, limit=report.max_gimbal_angle)
        handles, labels = ax_qa.get_legend_handles_labels()
        for ax in (ax_qa, ax_a, ax_trim):
            ax.get_legend().remove()
        fig.legend(handles, labels, loc="outside lower center", frameon=False,
                   ncols=min(len(handles), 5))
        text = title if title is not None else f"{report.problem.name}: {report.verdict}"
        fig.suptitle(literal(text), fontsize=12, fontweight="bold")
    return fig


# ---------------------------------------------------------------- trade studies


def _study_column(result, name):
    """``(values, ok)``: a column of a StudyResult as floats (NaN where missing), and the
    cases that succeeded."""
    values = np.array([np.nan if r.get(name) is None else float(r[name]) for r in result.rows])
    ok = np.array([bool(r["success"]) for r in result.rows])
    return values, ok


def _succeeded_mean(result, name):
    """The mean of a study column over its succeeded (verified) cases, NaN if none."""
    values, ok = _study_column(result, name)
    values = values[ok & np.isfinite(values)]
    return float(np.mean(values)) if values.size else math.nan


def _column_label(name):
    return literal(name.replace("_", " ") if "." not in name else name)


def plot_carpet(result, output=None, x=None, y=None, ax=None, levels=12):
    """Filled contours of ``output`` (default as :func:`plot_study`) over two varied
    inputs of a grid study (default: the first two), the cases marked (x: failed),
    labelled by the column names (SI units, as the table). Returns the axes."""
    output = output or _default_output(result)
    x = x or result.inputs[0]
    y = y or result.inputs[1]
    xs, _ = _study_column(result, x)
    ys, _ = _study_column(result, y)
    zs, ok = _study_column(result, output)
    ux, uy = np.unique(xs), np.unique(ys)
    grid = np.full((len(uy), len(ux)), np.nan)
    for xv, yv, zv, good in zip(xs, ys, zs, ok, strict=True):
        if good:
            grid[np.searchsorted(uy, yv), np.searchsorted(ux, xv)] = zv
    ax = _new_axes(ax)
    if np.isfinite(grid).sum() >= 4 and len(ux) > 1 and len(uy) > 1:
        filled = ax.contourf(ux, uy, np.ma.masked_invalid(grid), levels=levels, cmap="viridis")
        lines = ax.contour(ux, uy, np.ma.masked_invalid(grid), levels=filled.levels,
                           colors="k", linewidths=0.5)
        ax.clabel(lines, fontsize=7, fmt="%.4g")
        ax.figure.colorbar(filled, ax=ax, label=_column_label(output))
    ax.plot(xs[ok], ys[ok], "o", color="white", mec="k", ms=4, label=_case_label(result))
    if (~ok).any():
        ax.plot(xs[~ok], ys[~ok], "x", color="C3", ms=7, label="failed case")
    ax.set_xlabel(_column_label(x))
    ax.set_ylabel(_column_label(y))
    ax.set_title(f"{_column_label(output)} over the study")
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_dispersion(result, output=None, ax=None, bins=20):
    """Histogram of ``output`` (default as :func:`plot_study`) over the succeeded cases of
    a study, its mean and the +-3 sigma band marked. Returns the axes."""
    output = output or _default_output(result)
    values, ok = _study_column(result, output)
    v = values[ok & np.isfinite(values)]
    ax = _new_axes(ax)
    ax.hist(v, bins=bins, color="C0", alpha=0.8)
    if v.size:
        mean, sd = float(np.mean(v)), float(np.std(v))
        ax.axvline(mean, color="k", lw=1.2, label=f"mean {mean:.6g}")
        ax.axvspan(mean - 3 * sd, mean + 3 * sd, color="0.85", zorder=0,
                   label=f"+-3 sigma ({3 * sd:.3g})")
    ax.set_xlabel(_column_label(output))
    ax.set_ylabel("cases")
    ax.set_title(f"{_column_label(output)}: {v.size} of {len(values)} cases")
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_scatter_matrix(result, columns=None, fig=None):
    """Pairwise scatter of ``columns`` (default: the varied inputs and the objective) over
    the succeeded cases, histograms on the diagonal. Returns the figure."""
    columns = list(columns or (*result.inputs, "objective"))
    data = {c: _study_column(result, c) for c in columns}
    n = len(columns)
    fig = fig or Figure(figsize=(2.2 * n + 1, 2.2 * n + 1), layout="constrained")
    axes = np.atleast_2d(fig.subplots(n, n, squeeze=False))
    for i, row in enumerate(columns):
        for j, col in enumerate(columns):
            ax = axes[i, j]
            (yv, ok_y), (xv, ok_x) = data[row], data[col]
            ok = ok_x & ok_y
            if i == j:
                ax.hist(xv[ok], bins=15, color="C0", alpha=0.8)
            else:
                ax.plot(xv[ok], yv[ok], ".", ms=3, color="C0")
            if i == n - 1:
                ax.set_xlabel(_column_label(col), fontsize=8)
            if j == 0:
                ax.set_ylabel(_column_label(row), fontsize=8)
            ax.tick_params(labelsize=7)
    return fig


def plot_sensitivities(rates, ax=None, scale=None):
    """Horizontal bars of ``{input: d objective / d input}`` (a dict, or a StudyResult
    whose ``d_objective/d_<path>`` columns are averaged over its succeeded cases), each
    times ``scale[input]`` when given (e.g. the input's 1 % to compare inputs of different
    units: then the bar is the objective change per 1 % of the input). Returns the axes."""
    if hasattr(rates, "rows"):
        cols = [c for c in rates.rows[0] if c.startswith("d_objective/d_")] if rates.rows else []
        rates = {c.removeprefix("d_objective/d_"): _succeeded_mean(rates, c) for c in cols}
    names = list(rates)
    values = [rates[k] * (scale or {}).get(k, 1.0) for k in names]
    ax = _new_axes(ax, figsize=(6.4, 0.45 * len(names) + 1.2))
    ax.barh(range(len(names)), values, color=["C2" if v >= 0 else "C3" for v in values])
    ax.set_yticks(range(len(names)), [literal(k) for k in names], fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.invert_yaxis()
    ax.set_xlabel("d objective / d input" + (" x scale" if scale else " (SI)"))
    ax.set_title("Sensitivities at the optimum")
    return ax


def plot_study(result, output=None, ax=None):
    """The plot of a study: a carpet over its two inputs when it is a grid of at least
    2 x 2 over two numeric inputs, a line over a single numeric input (through the
    succeeded cases; the failed ones marked on the axis), else a histogram of ``output``
    (default: ``objective`` for a solve study, ``final_speed`` for a simulate study).
    Returns the axes."""
    output = output or _default_output(result)
    numeric = [c for c in result.inputs if _is_numeric(result, c)]
    cols = [np.unique(_study_column(result, c)[0]) for c in numeric]
    if (len(result.inputs) == 2 and len(numeric) == 2
            and np.prod([len(c) for c in cols]) <= len(result.rows)
            and min(len(c) for c in cols) >= 2):
        return plot_carpet(result, output, ax=ax)
    if len(result.inputs) == 1 and numeric and len(cols[0]) == len(result.rows):
        xs, ok = _study_column(result, numeric[0])
        ys, _ = _study_column(result, output)
        ax = _new_axes(ax)
        order = np.argsort(xs[ok])
        ax.plot(xs[ok][order], ys[ok][order], "-o", color="C0", label=_case_label(result))
        if (~ok).any():
            ax.plot(xs[~ok], np.zeros((~ok).sum()), "x", color="C3", ms=8, clip_on=False,
                    transform=ax.get_xaxis_transform(), label="failed case")
            ax.legend(loc="best", fontsize=8)
        ax.set_xlabel(_column_label(numeric[0]))
        ax.set_ylabel(_column_label(output))
        return ax
    return plot_dispersion(result, output, ax=ax)


def _default_output(result):
    have = result.columns()
    for name in ("objective", "final_speed"):
        if name in have:
            return name
    return next((c for c in have if c not in result.inputs and c != "case"
                 and _is_numeric(result, c)), "objective")


def _is_numeric(result, name):
    """Whether a study column holds numbers (None where missing; not True/False)."""
    values = [r.get(name) for r in result.rows if r.get(name) is not None]
    return bool(values) and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                for v in values)


def _case_label(result):
    return "verified case" if result.task == "solve" else "succeeded case"


def study_figure(result, output=None, figsize=None):
    """What ``ascent-opt sweep --plot`` draws: :func:`plot_study` of ``output`` and, when
    the table has sensitivities, :func:`plot_sensitivities` beside it: their mean over the
    succeeded cases times 1 % of each input's mean, so that inputs of different units
    compare. Returns the list of axes (their ``.figure`` is the Figure)."""
    from .study import sensitivity_column

    rated = bool(result.rows) and any(sensitivity_column(p) in result.rows[0]
                                      for p in result.inputs)
    with rc_context(STYLE):
        fig = Figure(figsize=figsize or ((12.8, 4.4) if rated else (6.4, 4.4)),
                     layout="constrained")
        axes = list(np.atleast_1d(fig.subplots(1, 2 if rated else 1,
                                               width_ratios=[3, 2] if rated else None)))
        plot_study(result, output, ax=axes[0])
        if rated:
            percent = {p: 0.01 * abs(_succeeded_mean(result, p)) for p in result.inputs}
            plot_sensitivities(result, ax=axes[1], scale=percent)
            axes[1].set_xlabel("objective change per 1 % of the input")
    return axes


__all__ = ["dashboard", "plot_losses", "plot_velocity_history",
           "plot_flight_path_angle_history", "plot_drag_loss_vs_thrust_to_weight",
           "plot_problem", "plot_winds", "plot_q_alpha", "plot_alpha", "plot_trim",
           "plot_static_margin", "plot_budget", "plot_poles", "plot_gust_response",
           "loads_dashboard", "plot_carpet", "plot_dispersion", "plot_scatter_matrix",
           "plot_sensitivities", "plot_study", "study_figure",
           "axis_label", "signals", "display_unit", "STYLE"]
