"""Result documents, units and files: the one JSON document of a Trajectory or a
Solution, its units table, its JSON encoder, and the JSON and CSV files written from it.

Inside, every number is SI with angles in radians. Every user surface shows the same
numbers in the problem's units (the units of the problem files: SI, angles in degrees,
load factors in g0), through :func:`ascent_opt.models.signals.surface_unit`, one rule for the
JSON documents, the CSV files, the text tables (:mod:`ascent_opt.cli`,
:meth:`ascent_opt.compare.Comparison.table`, which also show km and kPa) and the plots:

* :func:`signal_table` is the units table: every series (from the model's signal
  tables: states, controls, outputs, plus the loss integrals, time and the pitch
  attitude) and every summary entry (named after the series it is a value of), in SI;
  :func:`surface_units` is the same table in surface units.
* :func:`result_document` is the document (``simulate --json`` and ``solve --json``
  print it without the time series; :func:`save_result` writes it whole).
* :func:`dumps` is the JSON encoder: strict JSON, a non-finite number is ``null``.

Files (:func:`save_result`):

* JSON (``.json``): the document. Floats are written exactly (shortest round trip).
* CSV (``.csv``): a spreadsheet-ready table, one row per time sample, columns
  ``time [s]``, ``phase [-]`` and ``<series> [<unit>]`` (``gamma [deg]``,
  ``load_factor [g0]``); the rest of the document precedes it as ``# key: <json>``
  comment lines (``pandas.read_csv(path, comment="#")`` reads the table alone).

:func:`load_result` reads either back (also the version 1 files, SI and radians) into a
:class:`LoadedResult`, an immutable :class:`~ascent_opt.simulation.trajectory.Trajectory` with the
same series and summary in SI and radians.
"""

import contextlib
import copy
import functools
import io
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .models import dynamics
from .models.signals import Signal, nondimensional, surface_unit, table
from .pathlimits import by_field, peaks
from .problem import Problem, parse_objective, problem_from_dict, to_dict
from .simulation.losses import LOSS_SERIES, LossBudget
from .simulation.trajectory import Event, Trajectory

FORMAT = "ascent_opt.result"
VERSION = 2  # 2: surface units (angles in degrees), the summary at the top level
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}  # version 1 files
_LOSS_SIGNALS = (
    Signal(LOSS_SERIES[0], "m/s", "ideal delta-V (rocket alone)"),
    Signal(LOSS_SERIES[1], "m/s", "gravity loss"),
    Signal(LOSS_SERIES[2], "m/s", "drag loss"),
    Signal(LOSS_SERIES[3], "m/s", "steering loss"),
)
#: Quantities every flight has besides the model's series.
EXTRA_SIGNALS = table(
    ("time", "s", "time"),
    ("phase", "-", "phase index"),
    ("speed", "m/s", "speed"),
    ("pitch", "rad", "pitch attitude"),
)
#: Every numeric summary entry (of ``Trajectory.summary``, ``Solution.summary`` and
#: :class:`~ascent_opt.compare.ComparisonRow`) and the series it is a value of: its unit
#: is that series' unit in the model's signal tables.
SUMMARY_SERIES = {
    "final_time": "time",
    "final_mass": "m",
    "final_altitude": "altitude",
    "final_speed": "speed",
    "final_flight_path_angle": "flight_path_angle",
    "max_q": "dynamic_pressure",
    "max_q_time": "time",
    "max_q_altitude": "altitude",
    "max_load_factor": "load_factor",
    "max_load_factor_time": "time",
    "max_load_factor_altitude": "altitude",
    "max_axial_load_factor": "load_factor_axial",
    "pitchover_speed": "speed",
    "losses": LOSS_SERIES[0],
    "total_loss": LOSS_SERIES[0],
    "events": "time",
}
#: Summary entries that are no series' value (the pitch-over kick is an input, in deg).
_OTHER_SIGNALS = table(
    ("pitchover_angle", "deg", "pitch-over kick angle from vertical"),
    ("resim_max_path_violation", "-", "worst relative path-limit excess of the re-flight"),
    ("mesh_errors", "-", "largest relative defect per phase"),
    ("build_seconds", "s", "wall-clock time to build the NLP"),
    ("solve_seconds", "s", "wall-clock time to solve the NLP"),
    ("trim_ratio", "-", "sine of the trim gimbal angle (vehicles with airframe data)"),
)
#: Wall-clock times: seconds even in a nondimensional problem.
_CLOCK = {"build_seconds", "solve_seconds"}
#: Entries where None means "none" (no pitch-over), not a non-finite number.
_OPTIONAL = {"pitchover_speed", "pitchover_angle"}


def series_signals(kind="flat"):
    """``{name: Signal}`` of every series a ``kind`` (flat / cartesian / round) Trajectory
    holds: the model's controls, states and outputs (outputs win: ``alpha`` is the angle of
    attack) and the cumulative loss integrals."""
    return {s.name: s for s in _signal_rows(kind)[0]}


def signal_table(kind="flat"):
    """The units table: ``{name: Signal}`` (SI, radians) of everything a result reports.

    The series of :func:`series_signals`, the quantities of :data:`EXTRA_SIGNALS` (time,
    phase, speed, pitch attitude) and every summary entry of :data:`SUMMARY_SERIES`,
    whose unit is the unit of the series it is a value of (``final_flight_path_angle``:
    rad, ``max_load_factor``: ``-``), all from the model's signal tables. The surfaces
    show them through :func:`ascent_opt.models.signals.surface_unit` (:func:`surface_units`).
    """
    series, rest = _signal_rows(kind)
    return {s.name: s for s in (*series, *rest)}


@functools.cache
def _signal_rows(kind):
    model = dynamics.default_model(kind)
    series = {}
    for s in (*model.controls, *model.states, *model.outputs, *_LOSS_SIGNALS):
        series[s.name] = s
    known = {**{s.name: s for s in EXTRA_SIGNALS}, **series}
    rest = [s for s in EXTRA_SIGNALS if s.name not in series]
    rest += [Signal(key, known[name].unit, key.replace("_", " "))
             for key, name in SUMMARY_SERIES.items()]
    return tuple(series.values()), tuple(rest) + _OTHER_SIGNALS


def surface_units(kind="flat", nondimensional=False, display=False):
    """``{name: surface unit}`` of every entry of :func:`signal_table` (``"deg"`` for
    rad, ``"g0"`` for load factors; ``display``: km, kPa; ``nondimensional``: see
    :func:`ascent_opt.models.signals.surface_unit`)."""
    return {name: surface_unit(name, s.unit, display=display, nondimensional=nondimensional)[0]
            for name, s in signal_table(kind).items()}


def series_units(traj):
    """``{series name: SI unit}`` of a Trajectory's series (``"-"``: dimensionless)."""
    signals = series_signals(traj.model)
    return {name: signals[name].unit if name in signals else "" for name in traj.series}


def objective_unit(objective):
    """SI unit of an objective (``"maximize final_speed"``: m/s)."""
    return signal_table()[parse_objective(objective)[1]].unit


# ---------------------------------------------------------------- the document


def _split(obj, need_flight=True):
    """``(kind, flown trajectory or None, solution or None, problem or None)``."""
    from .nlp.optimize import Solution

    if isinstance(obj, Solution):
        if obj.resimulation is None and need_flight:
            why = ("it did not converge" if not obj.converged
                   else "it was solved with resimulate=False")
            raise ValueError(f"this Solution has no re-flight to save ({why}); save it as a "
                             ".json file, which holds its report")
        return "solution", obj.resimulation, obj, obj.problem
    if isinstance(obj, Trajectory):
        return "trajectory", obj, None, getattr(obj, "problem", None)
    raise TypeError(f"cannot save {type(obj).__name__}: give a Trajectory or a Solution")


def _scale(value, factor, inverse=False, restore_nan=False):
    """``value`` (a number, or lists and dicts of them) times ``factor`` (divided by it
    with ``inverse``). Other values pass; None stays None, or is NaN with ``restore_nan``
    (the encoder writes a non-finite number as null)."""
    if isinstance(value, dict):
        return {k: _scale(v, factor, inverse, restore_nan) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_scale(v, factor, inverse, restore_nan) for v in value]
    if value is None:
        return math.nan if restore_nan else None
    if isinstance(value, (bool, str)) or factor == 1.0:
        return value
    return float(value) / factor if inverse else float(value) * factor


def _factor(name, signals, objective=None):
    """SI -> surface factor of a summary entry or series (1 for what has no unit)."""
    if name == "objective" and objective is not None:
        return surface_unit(name, objective_unit(objective))[1]
    s = signals.get(name)
    return surface_unit(name, s.unit)[1] if s is not None else 1.0


def _summary(summary, signals, objective, inverse=False):
    """A summary (``summary()`` of a Trajectory or Solution) in surface units, or back."""
    out = {}
    for key, value in summary.items():
        if key == "resim_final_error":
            out[key] = {k: _scale(v, _factor(k, signals), inverse, inverse)
                        for k, v in value.items()}
        elif key in signals or key == "objective":
            out[key] = _scale(value, _factor(key, signals, objective), inverse,
                              inverse and key not in _OPTIONAL)
        else:
            out[key] = value
    return out


def _units(doc, flight, signals, nd, objective):
    """The ``units`` of a document: the surface unit of every entry that has one."""

    def unit(name, si):
        return surface_unit(name, si, nondimensional=nd and name not in _CLOCK)[0]

    out = {}
    for key in doc:
        if key == "objective" and objective is not None:
            out[key] = unit(key, objective_unit(objective))
        elif key == "resim_final_error":
            out[key] = {k: unit(k, signals[k].unit) for k in doc[key] if k in signals}
        elif key == "path_limits":
            out[key] = {f: "deg" if by_field(f).si_of is not None
                        else unit(by_field(f).output, signals[by_field(f).output].unit)
                        for f in doc[key] or ()}
        elif key == "shadow_prices" and objective is not None:
            per = unit("objective", objective_unit(objective))
            out[key] = {f: f"{per}/{by_field(f).limit_unit}".replace("-/", "1/")
                        for f in doc[key] or ()}
        elif key in signals:
            out[key] = unit(key, signals[key].unit)
    if flight is not None:
        out["time"], out["phase"] = unit("time", "s"), "-"
        out.update({n: unit(n, signals[n].unit) if n in signals else ""
                    for n in flight["series"]})
    return out


def _path_limits(problem, flight, signals):
    """The path limits in force against ``flight`` (:func:`ascent_opt.pathlimits.peaks`),
    limit and peak in surface units."""
    out = {}
    for name, p in peaks(problem.limits, flight).items():
        pl = by_field(name)
        if pl.si_of is not None:  # an angle whose sine is the output: shown in deg
            out[name] = {**p, "limit": math.degrees(pl.si_of(p["limit"])),
                         "peak": math.degrees(pl.si_of(p["peak"]))}
            continue
        f = surface_unit(pl.output, signals[pl.output].unit)[1]
        out[name] = {**p, "limit": p["limit"] * f, "peak": p["peak"] * f}
    return out


def _named(values, signals, inverse=False):
    """``{name: array}`` as lists in surface units (or, ``inverse``, as SI arrays)."""
    if inverse:
        return {k: np.asarray(v, dtype=float) / _factor(k, signals) for k, v in values.items()}
    return {k: (np.asarray(v, dtype=float) * _factor(k, signals)).tolist()
            for k, v in values.items()}


def _nodes(sol, signals):
    return [{
        "name": ph.name,
        "time": ph.time.tolist(),
        "states": _named(ph.states, signals),
        "control_time": ph.control_time.tolist(),
        "controls": _named(ph.controls, signals),
        "point_time": ph.point_time.tolist(),
        "outputs": _named(ph.outputs, signals),
    } for ph in sol.phases]


def result_document(obj, problem=None, source=None, series=True):
    """The JSON document of a Trajectory or Solution, in surface units (plain dict).

    The one document of every result: ``simulate --json`` and ``solve --json`` print it
    with ``series=False``, :func:`save_result` writes it whole. Angles are in degrees,
    load factors in g0, everything else SI (the problem's units); ``units`` states the
    unit of every entry (``"nondimensional"`` for lengths, speeds, times and masses of a
    nondimensional problem, see :func:`ascent_opt.models.signals.nondimensional`).

    Keys: ``format``, ``version``, ``kind`` (trajectory / solution), ``model``,
    ``problem`` (its name), ``description``, ``source`` (where it came from),
    ``nondimensional``, ``has_air``; then every entry of the object's ``summary()``
    (``success``, ``final_time``, ``final_mass``, ..., ``losses`` with its
    ``closure_error``; a Solution adds ``objective``, ``outcome``, ``status``, timings
    and the re-flight's check); ``path_limits`` (each limit in force against what was
    flown, for a solve its re-flight: limit, peak, time, relative excess; None without
    a problem or a flight), ``units``, ``definition`` (the problem as a nested dict,
    infinite limits as ``"inf"``) and, with ``series``, ``flight``: the flown line (a
    Solution's CVODES re-flight) with its ``losses``, ``phase_names``, ``events``,
    ``time`` (s), ``phase``, ``series`` and ``nodes`` (a Solution's collocation nodes per
    phase, else None).

    ``problem`` is needed for a Trajectory (which does not carry its problem); a
    Solution brings its own.
    """
    kind, traj, sol, own = _split(obj, need_flight=series)
    problem = problem if problem is not None else own
    if isinstance(problem, dict):
        problem = problem_from_dict(problem)
    model = traj.model if traj is not None else problem.model
    signals = signal_table(model)
    objective = sol.problem.objective if sol is not None else None
    nd = nondimensional(problem) if problem is not None else False
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "kind": kind,
        "model": model,
        "problem": problem.name if problem is not None else None,
        "description": problem.description if problem is not None else None,
        "source": None if source is None else str(source),
        "nondimensional": nd,
        "has_air": problem.atmosphere.has_air if problem is not None else True,
    }
    doc.update(_summary(obj.summary(), signals, objective))
    doc["losses"]["closure_error"] = obj.losses.closure_error
    # the limits against what was flown (a solve: its re-flight); None: nothing to hold
    doc["path_limits"] = (_path_limits(problem, traj, signals)
                          if traj is not None and problem is not None else None)
    flight = None
    if series:
        b = traj.losses
        flight = {
            "losses": {k: getattr(b, k) for k in ("ideal", "gravity", "drag", "steering",
                                                  "rotation", "achieved")},
            "phase_names": list(traj.phase_names),
            "events": [{"name": e.name, "time": e.time} for e in traj.events],
            "time": traj.time.tolist(),
            "phase": [int(p) for p in traj.phase],
            "series": _named(traj.series, signals),
            "nodes": _nodes(sol, signals) if sol is not None else None,
        }
    doc["units"] = _units(doc, flight, signals, nd, objective)
    doc["definition"] = to_dict(problem) if isinstance(problem, Problem) else None
    if flight is not None:
        doc["flight"] = flight
    return doc


def jsonable(obj):
    """``obj`` as plain JSON data: NumPy numbers and arrays as Python ones, tuples as
    lists, a non-finite float as None (strict JSON has no NaN or Infinity)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def dumps(doc, indent=2):
    """The JSON encoder of every document: strict JSON text, non-finite numbers as null."""
    return json.dumps(jsonable(doc), indent=indent, allow_nan=False)


# ---------------------------------------------------------------- saving

_TABLE_KEYS = ("time", "phase", "series")  # the CSV table; the rest is on '#' lines


def _csv_text(doc):
    buf = io.StringIO()
    buf.write(f"# {FORMAT} v{VERSION} (CSV): one row per time sample, units in the column "
              "names (SI, angles in deg, load factors in g0); the rest of the document on the "
              "'# key: <json>' lines\n")
    flight = doc["flight"]
    for key, value in doc.items():
        if key == "flight":
            value = {k: v for k, v in flight.items() if k not in _TABLE_KEYS}
        buf.write(f"# {key}: {json.dumps(jsonable(value), allow_nan=False)}\n")
    names = list(flight["series"])
    units = doc["units"]
    header = [f"time [{units.get('time') or 's'}]", "phase [-]"] + [
        f"{n} [{units.get(n) or '-'}]" for n in names]  # nondimensional problems: so named
    buf.write(",".join(header) + "\n")
    data = np.column_stack([np.asarray(flight["time"], float),
                            np.asarray(flight["phase"], float)]
                           + [np.asarray(flight["series"][n], float) for n in names])
    np.savetxt(buf, data, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def save_result(obj, path: str | os.PathLike, problem=None, source=None) -> Path:
    """Write a Trajectory or Solution to ``path`` (``.json`` or ``.csv``); return the Path.

    See :func:`result_document` for the content; ``problem`` (a Trajectory's problem) is
    saved for provenance.
    """
    from .problem import Problem
    from .validation import ProblemError

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".csv"):
        raise ValueError(f"save_result: {str(path)!r} must end in .json or .csv")
    if problem is not None and not isinstance(problem, Problem):
        raise ProblemError(f"save_result: problem = {problem!r}: give the Problem (or None)")
    doc = result_document(obj, problem, source)
    write_atomic(path, dumps(doc) + "\n" if suffix == ".json" else _csv_text(doc))
    return path


def write_atomic(path, text):
    """Write ``text`` to ``path`` through a temporary file in the same directory and a
    rename, so ``path`` holds either its old content or all of the new, never a part; the
    file gets the permissions of a newly created one (0666 less the umask), as ``open``
    gives, not the temporary file's 0600.

    An existing ``path`` that is no regular file (a FIFO, a device) is refused (the rename
    would put a file in its place): ValueError. A failure (a full disk, a directory one
    cannot write in) raises the OSError with ``path`` as its file name, never the
    temporary file's."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise ValueError(f"{str(path)!r} is not a regular file (a FIFO, device or socket); "
                         "write to a file")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as e:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(e, OSError) and e.errno is not None:
            raise OSError(e.errno, e.strerror, str(path)) from None  # its subclass, by errno
        raise


def _umask():
    """The process's umask (read by setting it, then restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# ---------------------------------------------------------------- loading


@dataclass(frozen=True)
class NodeSeries:
    """Collocation nodes of one saved phase (see :class:`~ascent_opt.nlp.optimize.PhaseResult`)."""

    name: str
    time: np.ndarray
    states: dict
    control_time: np.ndarray
    controls: dict
    point_time: np.ndarray
    outputs: dict

    def __post_init__(self):
        for a in (self.time, self.control_time, self.point_time, *self.states.values(),
                  *self.controls.values(), *self.outputs.values()):
            a.setflags(write=False)


@dataclass(frozen=True)
class LoadedResult(Trajectory):
    """A result read back by :func:`load_result`: a Trajectory with its saved summary.

    Everything a Trajectory has (``series``, ``time``, ``events``, ``losses``,
    ``sample``, ``at_max``, ``to_pandas``...) in SI and radians, plus ``kind``
    (trajectory / solution), ``units`` (the SI unit per series), ``definition`` (the
    problem as saved), ``nodes`` (a Solution's collocation nodes per phase, else ``()``)
    and ``source``.
    :meth:`summary` is the summary saved with it (for a Solution: the optimizer's).
    """

    kind: str = "trajectory"
    saved_summary: dict = field(default_factory=dict, repr=False)
    units: dict = field(default_factory=dict, repr=False)
    definition: dict | None = field(default=None, repr=False)
    nodes: tuple = field(default=(), repr=False)
    source: str | None = None

    def summary(self):
        """The saved summary (a copy), as the saved object's ``summary()`` returned it."""
        return copy.deepcopy(self.saved_summary)

    @property
    def problem(self):
        """The saved problem, rebuilt and validated, or None if none was saved."""
        if self.definition is None:
            return None
        return problem_from_dict(self.definition)


#: Document entries that are not the saved object's summary.
_HEAD_KEYS = ("format", "version", "kind", "model", "problem", "description", "source",
              "nondimensional", "has_air", "path_limits", "units", "definition", "flight")


def _array(values, dtype=float):
    return np.asarray([math.nan if v is None else v for v in values], dtype=dtype)


def _from_document(doc, path):
    if doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not an {FORMAT} file (format = {doc.get('format')!r})")
    if doc.get("version") == 1:
        return _from_version_1(doc)
    if doc.get("version") != VERSION:
        raise ValueError(f"{path}: result version {doc.get('version')!r}; this ascent_opt "
                         f"reads versions 1 and {VERSION}")
    flight = doc.get("flight")
    if flight is None:
        raise ValueError(f"{path}: this document holds no time series (the summary that "
                         "'ascent-opt simulate/solve --json' prints); write the result with "
                         "save_result or '--out FILE.csv' to load it back")
    signals = signal_table(doc["model"])
    summary = _summary({k: v for k, v in doc.items() if k not in _HEAD_KEYS}, signals,
                       doc.get("objective_name"), inverse=True)
    summary["losses"] = {k: v for k, v in summary["losses"].items() if k != "closure_error"}
    series = _named(flight["series"], signals, inverse=True)
    nodes = tuple(NodeSeries(
        n["name"], _array(n["time"]), _named(n["states"], signals, inverse=True),
        _array(n["control_time"]), _named(n["controls"], signals, inverse=True),
        _array(n["point_time"]), _named(n["outputs"], signals, inverse=True))
        for n in (flight.get("nodes") or ()))
    losses = {k: math.nan if v is None else v for k, v in flight["losses"].items()}
    units = {"time": "s", "phase": "-",
             **{n: signals[n].unit if n in signals else "" for n in series}}
    return LoadedResult(
        doc["model"], _array(flight["time"]), series, _array(flight["phase"], int),
        tuple(flight["phase_names"]),
        tuple(Event(e["name"], float(e["time"])) for e in flight["events"]),
        LossBudget(**losses), bool(doc["success"]),
        doc["status"] if doc["kind"] == "solution" else doc["message"],
        kind=doc["kind"], saved_summary=summary, units=units,
        definition=doc["definition"], nodes=nodes, source=doc["source"])


def _decode(obj):
    """A version 1 document with its ``"nan"``, ``"inf"``, ``"-inf"`` strings as floats."""
    if isinstance(obj, dict):
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    if isinstance(obj, str) and obj in _NONFINITE:
        return _NONFINITE[obj]
    return obj


def _from_version_1(doc):
    """A version 1 document (SI and radians throughout, the summary nested)."""
    definition = doc["problem"]
    doc = _decode({k: v for k, v in doc.items() if k != "problem"})
    series = {k: np.asarray(v, dtype=float) for k, v in doc["series"].items()}
    nodes = tuple(NodeSeries(
        n["name"], np.asarray(n["time"], float),
        {k: np.asarray(v, float) for k, v in n["states"].items()},
        np.asarray(n["control_time"], float),
        {k: np.asarray(v, float) for k, v in n["controls"].items()},
        np.asarray(n["point_time"], float),
        {k: np.asarray(v, float) for k, v in n["outputs"].items()})
        for n in (doc.get("nodes") or ()))
    return LoadedResult(
        doc["model"], np.asarray(doc["time"], dtype=float), series,
        np.asarray(doc["phase"], dtype=int), tuple(doc["phase_names"]),
        tuple(Event(e["name"], float(e["time"])) for e in doc["events"]),
        LossBudget(**doc["losses"]), bool(doc["success"]), doc["message"],
        kind=doc["kind"], saved_summary=doc["summary"], units=doc["units"],
        definition=definition, nodes=nodes, source=doc["source"])


def _read_csv(text, path):
    """The document of a CSV file: its '# key: <json>' lines and its table."""
    doc, body = {}, []
    for line in text.splitlines():
        if line.startswith("# ") and ": " in line and not body:
            key, _, value = line[2:].partition(": ")
            if key.isidentifier():
                doc[key] = json.loads(value)
        elif line and not line.startswith("#"):
            body.append(line)
    if not body:
        raise ValueError(f"{path}: no table in this CSV file")
    header = [h.rsplit(" [", 1)[0] for h in body[0].split(",")]
    data = np.loadtxt(io.StringIO("\n".join(body[1:])), delimiter=",", ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(header)} names")
    table = {"time": data[:, 0].tolist(), "phase": data[:, 1].astype(int).tolist(),
             "series": {name: data[:, j].tolist() for j, name in enumerate(header) if j >= 2}}
    if doc.get("version") == 1:
        doc.update(table)
    elif isinstance(doc.get("flight"), dict):
        doc["flight"].update(table)
    return doc


def load_result(path: str | os.PathLike) -> "LoadedResult":
    """Read a result written by :func:`save_result` (``.json`` or ``.csv``).

    Returns
    -------
    LoadedResult
        Same series, events, losses and summary as the saved object, back in SI and
        radians (the file holds them in surface units, angles in degrees).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".csv"):
        raise ValueError(f"load_result: {str(path)!r} must end in .json or .csv")
    text = path.read_text()
    doc = json.loads(text) if suffix == ".json" else _read_csv(text, path)
    return _from_document(doc, path)


__all__ = ["save_result", "load_result", "result_document", "LoadedResult", "NodeSeries",
           "series_units", "series_signals", "signal_table", "surface_units", "objective_unit",
           "jsonable", "dumps", "SUMMARY_SERIES", "EXTRA_SIGNALS"]
