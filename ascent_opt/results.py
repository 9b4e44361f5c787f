"""Saving and loading results: JSON and CSV files of a Trajectory or a Solution.

A result file holds the summary (``summary()`` of the object), every time series with
its unit, the events and phases, and, for provenance, the exact problem inputs
(:func:`ascent_opt.problem.to_dict`). A Solution is saved as its CVODES re-flight
(the time series) plus its collocation nodes per phase and its own summary.

* JSON (``.json``): one document, see :func:`result_document`. Floats are written
  with 17 significant digits (exact round trip); non-finite floats as the strings
  ``"nan"``, ``"inf"``, ``"-inf"`` (strict JSON has no NaN).
* CSV (``.csv``): a spreadsheet-ready table, one row per time sample, columns
  ``time [s]``, ``phase [-]`` and ``<series> [<unit>]``; the metadata of the JSON
  document precede it as ``# key: <json>`` comment lines (``pandas.read_csv(path,
  comment="#")`` reads the table alone).

:func:`load_result` reads either back into a :class:`LoadedResult`, an immutable
:class:`~ascent_opt.trajectory.Trajectory` with the same series and summary.
"""

import contextlib
import copy
import io
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import dynamics
from .losses import LOSS_SERIES, LossBudget
from .problem import Problem, problem_from_dict, to_dict
from .signals import Signal
from .trajectory import Event, Trajectory

FORMAT = "ascent_opt.result"
VERSION = 1
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
_LOSS_SIGNALS = (
    Signal(LOSS_SERIES[0], "m/s", "ideal delta-V (rocket alone)"),
    Signal(LOSS_SERIES[1], "m/s", "gravity loss"),
    Signal(LOSS_SERIES[2], "m/s", "drag loss"),
    Signal(LOSS_SERIES[3], "m/s", "steering loss"),
)


def series_signals(kind="flat"):
    """``{name: Signal}`` of every series a ``kind`` (flat / round) Trajectory holds:
    the model's controls, states and outputs (outputs win: ``alpha`` is the angle of
    attack) and the cumulative loss integrals."""
    model = dynamics.default_model(kind)
    table = {}
    for s in (*model.controls, *model.states, *model.outputs, *_LOSS_SIGNALS):
        table[s.name] = s
    return table


def series_units(traj):
    """``{series name: SI unit}`` of a Trajectory's series (``"-"``: dimensionless)."""
    table = series_signals(traj.model)
    return {name: table[name].unit if name in table else "" for name in traj.series}


# ---------------------------------------------------------------- the document


def _split(obj):
    """``(kind, trajectory, solution or None, problem or None)`` of what is being saved."""
    from .optimize import Solution

    if isinstance(obj, Solution):
        if obj.resimulation is None:
            raise ValueError("this Solution has no re-flight to save: solve with "
                             "resimulate=True (the default)")
        return "solution", obj.resimulation, obj, obj.problem
    if isinstance(obj, Trajectory):
        return "trajectory", obj, None, getattr(obj, "problem", None)
    raise TypeError(f"cannot save {type(obj).__name__}: give a Trajectory or a Solution")


def _nodes(sol):
    out = []
    for ph in sol.phases:
        out.append({
            "name": ph.name,
            "time": ph.time.tolist(),
            "states": {k: np.asarray(v).tolist() for k, v in ph.states.items()},
            "control_time": ph.control_time.tolist(),
            "controls": {k: np.asarray(v).tolist() for k, v in ph.controls.items()},
            "point_time": ph.point_time.tolist(),
            "outputs": {k: np.asarray(v).tolist() for k, v in ph.outputs.items()},
        })
    return out


def result_document(obj, problem=None, source=None):
    """The JSON document of a Trajectory or Solution (plain dict, SI units).

    Keys: ``format``, ``version``, ``kind`` (trajectory / solution), ``model``,
    ``success``, ``message``, ``summary`` (the object's ``summary()``), ``losses``
    (the flown line's budget, m/s), ``phase_names``, ``events``, ``units`` (per
    series), ``time`` (s), ``phase``, ``series``, ``nodes`` (Solution: collocation
    nodes per phase, else None), ``problem`` (``to_dict`` of the problem, or None) and
    ``source`` (where the problem came from, or None).

    ``problem`` is needed for a Trajectory (which does not carry its problem); a
    Solution brings its own.
    """
    kind, traj, sol, own = _split(obj)
    problem = problem if problem is not None else own
    b = traj.losses
    return {
        "format": FORMAT,
        "version": VERSION,
        "kind": kind,
        "model": traj.model,
        "success": bool(obj.success),
        "message": traj.message if sol is None else sol.status,
        "summary": obj.summary(),
        "losses": {k: getattr(b, k) for k in ("ideal", "gravity", "drag", "steering",
                                              "rotation", "achieved")},
        "phase_names": list(traj.phase_names),
        "events": [{"name": e.name, "time": e.time} for e in traj.events],
        "units": {"time": "s", "phase": "-", **series_units(traj)},
        "time": traj.time.tolist(),
        "phase": [int(p) for p in traj.phase],
        "series": {k: np.asarray(v).tolist() for k, v in traj.series.items()},
        "nodes": _nodes(sol) if sol is not None else None,
        "problem": to_dict(problem) if isinstance(problem, Problem) else problem,
        "source": None if source is None else str(source),
    }


def _encode(obj):
    """``obj`` with non-finite floats as ``"nan"``, ``"inf"``, ``"-inf"``."""
    if isinstance(obj, dict):
        return {k: _encode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_encode(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, np.floating):
        return _encode(float(obj))
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _decode(obj):
    """Inverse of :func:`_encode`."""
    if isinstance(obj, dict):
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    if isinstance(obj, str) and obj in _NONFINITE:
        return _NONFINITE[obj]
    return obj


def dumps(doc):
    """Strict JSON text of a result document."""
    return json.dumps(_encode(doc), indent=1, allow_nan=False)


# ---------------------------------------------------------------- saving

_META_KEYS = ("format", "version", "kind", "model", "success", "message", "summary", "losses",
              "phase_names", "events", "units", "nodes", "problem", "source")


def _csv_text(doc):
    buf = io.StringIO()
    buf.write(f"# {FORMAT} v{VERSION} (CSV): one row per time sample, SI units in the "
              "column names; metadata on the '# key: <json>' lines\n")
    for key in _META_KEYS:
        buf.write(f"# {key}: {json.dumps(_encode(doc[key]), allow_nan=False)}\n")
    names = list(doc["series"])
    units = doc["units"]
    header = ["time [s]", "phase [-]"] + [f"{n} [{units.get(n) or '-'}]" for n in names]
    buf.write(",".join(header) + "\n")
    table = np.column_stack([np.asarray(doc["time"], float), np.asarray(doc["phase"], float)]
                            + [np.asarray(doc["series"][n], float) for n in names])
    np.savetxt(buf, table, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def save_result(obj, path, problem=None, source=None):
    """Write a Trajectory or Solution to ``path`` (``.json`` or ``.csv``); return the Path.

    See :func:`result_document` for the content; ``problem`` (a Trajectory's problem) is
    saved for provenance.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".csv"):
        raise ValueError(f"save_result: {str(path)!r} must end in .json or .csv")
    doc = result_document(obj, problem, source)
    write_atomic(path, dumps(doc) + "\n" if suffix == ".json" else _csv_text(doc))
    return path


def write_atomic(path, text):
    """Write ``text`` to ``path`` through a temporary file in the same directory and a
    rename, so ``path`` holds either its old content or all of the new, never a part."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# ---------------------------------------------------------------- loading


@dataclass(frozen=True)
class NodeSeries:
    """Collocation nodes of one saved phase (see :class:`~ascent_opt.optimize.PhaseResult`)."""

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
    ``sample``, ``at_max``, ``to_pandas``...), plus ``kind`` (trajectory / solution),
    ``units`` per series, ``definition`` (the problem as saved), ``nodes`` (a
    Solution's collocation nodes per phase, else ``()``) and ``source``.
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


def _from_document(doc, path):
    if doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not an {FORMAT} file (format = {doc.get('format')!r})")
    if doc.get("version") != VERSION:
        raise ValueError(f"{path}: result version {doc.get('version')!r}; this ascent_opt "
                         f"reads version {VERSION}")
    doc = _decode(doc)
    series = {k: np.asarray(v, dtype=float) for k, v in doc["series"].items()}
    nodes = tuple(NodeSeries(
        n["name"], np.asarray(n["time"], float),
        {k: np.asarray(v, float) for k, v in n["states"].items()},
        np.asarray(n["control_time"], float),
        {k: np.asarray(v, float) for k, v in n["controls"].items()},
        np.asarray(n["point_time"], float),
        {k: np.asarray(v, float) for k, v in n["outputs"].items()})
        for n in (doc.get("nodes") or ()))
    lo = doc["losses"]
    return LoadedResult(
        doc["model"], np.asarray(doc["time"], dtype=float), series,
        np.asarray(doc["phase"], dtype=int), tuple(doc["phase_names"]),
        tuple(Event(e["name"], float(e["time"])) for e in doc["events"]),
        LossBudget(**lo), bool(doc["success"]), doc["message"],
        kind=doc["kind"], saved_summary=doc["summary"], units=doc["units"],
        definition=doc["problem"], nodes=nodes, source=doc["source"])


def _read_csv(text, path):
    meta, body = {}, []
    for line in text.splitlines():
        if line.startswith("# ") and ": " in line and not body:
            key, _, value = line[2:].partition(": ")
            if key in _META_KEYS:
                meta[key] = json.loads(value)
        elif line and not line.startswith("#"):
            body.append(line)
    if not body:
        raise ValueError(f"{path}: no table in this CSV file")
    header = [h.rsplit(" [", 1)[0] for h in body[0].split(",")]
    data = np.loadtxt(io.StringIO("\n".join(body[1:])), delimiter=",", ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(header)} names")
    doc = dict(meta)
    doc["time"] = data[:, 0]
    doc["phase"] = data[:, 1].astype(int)
    doc["series"] = {name: data[:, j] for j, name in enumerate(header) if j >= 2}
    return doc


def load_result(path):
    """Read a result written by :func:`save_result` (``.json`` or ``.csv``).

    Returns
    -------
    LoadedResult
        Same series, events, losses and summary as the saved object.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".csv"):
        raise ValueError(f"load_result: {str(path)!r} must end in .json or .csv")
    text = path.read_text()
    doc = json.loads(text) if suffix == ".json" else _read_csv(text, path)
    return _from_document(doc, path)


__all__ = ["save_result", "load_result", "result_document", "LoadedResult", "NodeSeries",
           "series_units", "series_signals", "dumps"]
