"""The problem file's JSON Schema and its Markdown reference, generated from the dataclasses.

One source: the sections, keys and Python types are the fields of
:class:`~ascent_opt.problem.Problem` and the dataclasses it holds
(:class:`~ascent_opt.vehicle.Vehicle`, :class:`~ascent_opt.vehicle.Stage`,
:class:`~ascent_opt.airframe.Airframe`, :class:`~ascent_opt.earth.Body`, ...); the meanings and
units are the numpydoc ``Parameters`` entries of their docstrings; the bounds, enums and table
shapes are read from their validation code as it runs: each class is built once from a few
valid inputs (``_PROBES``) while the checks of :mod:`ascent_opt.validation` (``positive``,
``in_range``, ``one_of``, ``table_rows``, ...) record the field, bound and unit they are asked
to check. Only what neither says is written here: descriptions of fields whose class
docstring has no ``Parameters`` entry (``_DOC``), units no docstring or check names
(``_UNITS``), and bounds the classes check by hand rather than through a named check
(``_HAND``). ``tests/test_schema.py`` checks every field is in the schema, every bound the
schema states is one the classes enforce, and the committed files are up to date.

Write the schema (package data, ``ascent_opt/schemas/problem.schema.json``) and, for the docs,
the Markdown reference (``--check``: write nothing, exit 1 if a file is stale)::

    python -m ascent_opt.schema --markdown docs/guide/problem-reference.md
    python -m ascent_opt.schema --check --markdown docs/guide/problem-reference.md
"""

import argparse
import dataclasses
import inspect
import json
import math
import re
import sys
import threading
import types
import typing
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

from . import airframe as _airframe_mod
from . import earth as _earth_mod
from . import problem as _problem_mod
from . import vehicle as _vehicle_mod
from .airframe import Airframe
from .earth import Body, LaunchSite
from .models import atmosphere as _atmosphere_mod
from .models.atmosphere import Atmosphere
from .problem import (
    QUANTITIES,
    Guidance,
    InitialState,
    Limits,
    Problem,
    Target,
    Verification,
)
from .vehicle import Stage, Vehicle

__all__ = ["SCHEMA_PATH", "SECTIONS", "problem_schema", "reference_markdown", "schema_json",
           "main"]

#: The committed schema, package data.
SCHEMA_PATH = Path(str(resources.files("ascent_opt").joinpath("schemas/problem.schema.json")))

#: The problem file's tables in reading order: (TOML header, dataclass, how it is written).
SECTIONS = (
    ("top level", Problem, "keys before the first table"),
    ("[vehicle]", Vehicle, "the vehicle: payload, fairing and its stages"),
    ("[[vehicle.stages]]", Stage, "one table per stage, in firing order"),
    ("[vehicle.stages.airframe]", Airframe,
     "after a [[vehicle.stages]] table: the moment data of the stack that flies while that "
     "stage burns (loads analysis, gimbal limit)"),
    ("[body]", Body, "the planet or moon flown from; [earth] is the same table's older name "
     "(give one of them)"),
    ("[atmosphere]", Atmosphere, "the air"),
    ("[site]", LaunchSite, "the launch site (round model)"),
    ("[initial]", InitialState, "the state at t = 0 (flat models) and the tower"),
    ("[guidance]", Guidance, "the simulator's steering, also the optimizer's initial guess"),
    ("[limits]", Limits, "path limits"),
    ("[target]", Target, "final conditions; a key left out leaves that quantity free"),
    ("[verification]", Verification, "tolerances of the re-flight that verifies an optimum"),
)

# ------------------------------------------------------------------ what the code does not say

#: Meanings of fields whose class docstring has no ``Parameters`` entry for them.
_DOC = {
    (Problem, "vehicle"): "The [vehicle] table with its [[vehicle.stages]] (required).",
    (Problem, "name"): "Name of the problem in reports and result files.",
    (Problem, "description"): "Free text: what the problem is and where it comes from.",
    (Problem, "earth"): "The [earth] table: the [body] table under its older name.",
    (Problem, "body"): "The [body] table: the Earth, the Moon, Mars or a custom body.",
    (Problem, "atmosphere"): "The [atmosphere] table.",
    (Problem, "site"): "The [site] table.",
    (Problem, "initial"): "The [initial] table.",
    (Problem, "guidance"): "The [guidance] table.",
    (Problem, "limits"): "The [limits] table.",
    (Problem, "target"): "The [target] table.",
    (Problem, "verification"): "The [verification] table.",
    (Problem, "max_time"): "Upper bound on the optimizer's total flight time (s).",
    (Problem, "pitchover_speed_bounds"):
        "[lower, upper] pitch-over speed the optimizer may choose for a gravity turn (m/s).",
    (Problem, "pitchover_angle_bounds"):
        "[lower, upper] pitch-over kick angle from vertical the optimizer may choose (deg).",
    (Vehicle, "stages"): "The stages, fired in order; the first lifts off.",
    (Vehicle, "payload_mass"): "Payload carried to the end of the flight (kg).",
    (Vehicle, "name"): "Name of the vehicle.",
    (Vehicle, "fairing_mass"): "Payload fairing, jettisoned at the burn-out of stage "
                               "fairing_stage (kg).",
    (Vehicle, "fairing_stage"): "0-based index of the stage whose burn-out drops the fairing "
                                "(not the last stage).",
    (Stage, "name"): "Name of the stage in reports.",
    (Stage, "wet_mass"): "Loaded mass (kg), instead of propellant_mass: the propellant is "
                         "wet_mass - dry_mass. A problem-file key only.",
    (Guidance, "pitch_rate"): "Program pitch_rate: rate at which the pitch attitude falls "
                              "after the rise (deg/s).",
    (Guidance, "pitch_duration"): "Program pitch_rate: how long the pitch rate is held before "
                                  "the gravity turn (s).",
    (Guidance, "pitch_table"): "Program pitch_table: rows of [time s, pitch deg] (90 = "
                               "vertical) after the rise, times increasing strictly; at least "
                               "2 rows for that program.",
    (InitialState, "speed"): "Initial speed (m/s).",
    (InitialState, "flight_path_angle"): "Initial flight-path angle from the horizontal (deg).",
    (InitialState, "altitude"): "Initial altitude (m).",
    (InitialState, "range"): "Initial downrange distance (m).",
    (Target, "altitude"): "Final altitude (m): a number (fixed) or [lower, upper].",
    (Target, "speed"): "Final speed (m/s; inertial on the round Earth): a number or "
                       "[lower, upper].",
    (Target, "flight_path_angle"): "Final flight-path angle (deg): a number or [lower, upper].",
    (Target, "vx"): "Final horizontal (downrange) velocity, flat models (m/s): a number or "
                    "[lower, upper].",
    (Target, "vy"): "Final vertical velocity, flat models (m/s): a number or [lower, upper].",
    (Target, "final_time"): "Duration of the flight (s): a number or [lower, upper].",
    (Target, "final_mass"): "Final mass (kg; e.g. an exact payload plus the propellant left): "
                            "a number or [lower, upper].",
    (Target, "inclination"): "Orbit inclination, round model (deg).",
    (Target, "perigee_altitude"): "Orbit perigee altitude, with apogee_altitude (m).",
    (Target, "apogee_altitude"): "Orbit apogee altitude, with perigee_altitude (m).",
    (Target, "semi_major_axis"): "Orbit semi-major axis, with eccentricity (m).",
    (Target, "eccentricity"): "Orbit eccentricity, with semi_major_axis.",
    (Target, "raan"): "Right ascension of the ascending node, with argument_of_perigee, "
                      "semi_major_axis, eccentricity and inclination: the orbit fixed (deg).",
    (Target, "argument_of_perigee"): "Argument of perigee, with raan (deg).",
}

#: Notes appended to a docstring's description.
_NOTES = {
    (Problem, "model"): "A model registered in Python (register_model, define_model) loads "
                        "too; the schema lists the bundled ones.",
}

#: Units that neither the docstring nor the checks name ("" for dimensionless).
_UNITS = {
    (Verification, "max_refinements"): "",
    (Vehicle, "fairing_stage"): "",
    (Target, "eccentricity"): "",
    (Body, "j2"): "",
    (Atmosphere, "gamma"): "",
}

#: Bounds and shapes the classes check by hand, not through a named check of
#: ascent_opt.validation (tests/test_schema.py checks each is enforced).
_HAND = {
    (Airframe, "thrust_dispersion"): {"minimum": 0.0, "exclusiveMaximum": 1.0},
    (Airframe, "cg_full"): {"exclusiveMinimum": 0.0},
    (Airframe, "cg_empty"): {"exclusiveMinimum": 0.0},
    (Verification, "max_refinements"): {"minimum": 0, "maximum": 20},
    (Target, "perigee_altitude"): {"minimum": 0.0},
    (Target, "eccentricity"): {"minimum": 0.0, "exclusiveMaximum": 1.0},
    (Guidance, "pitch_table"): {"columns": ({"minimum": 0.0}, {"minimum": -90.0,
                                                               "maximum": 90.0})},
}

#: Defaults the problem loader supplies (not the dataclass's own).
_LOADER_DEFAULTS = {
    (Problem, "name"): "the file name without .toml",
    (Stage, "name"): "stage1, stage2, ... by position",
    (Body, "radius"): "the preset's",
    (Body, "mu"): "the preset's",
    (Body, "rotation_rate"): "the preset's (0 for a custom body)",
    (Body, "surface_gravity"): "g0 on the Earth, mu / radius^2 elsewhere",
}

#: Keys a problem file may give that are not fields: (class, key, JSON type, sibling key
#: it replaces).
_ALIASES = ((Stage, "wet_mass", "propellant_mass"), (Problem, "body", "earth"))

_KNOWN_UNITS = {"m", "m/s", "m/s^2", "kg", "N", "s", "deg", "deg/s", "Pa", "Pa deg", "m^2",
                "1/rad", "rad/s", "m^3/s^2", "kg/m^3", "kg m^2", "K", "J/(kg K)"}

_STAGE = {"dry_mass": 1000.0, "propellant_mass": 9000.0, "thrust_vac": 3.0e5,
          "isp_vac": 300.0, "thrust_sl": 2.9e5, "min_throttle": 0.5}
_AIRFRAME = {"reference_length": 3.0, "center_of_pressure": 20.0, "cg_full": 10.0,
             "cg_empty": 12.0, "inertia_full": 1.0e6, "inertia_empty": 5.0e5,
             "gimbal_station": 1.0, "normal_force_slope": 2.0, "gimbal_range": 6.0}

#: Valid inputs each class is built from while its checks are recorded (and the bases the
#: tests break one field of): together they reach every check.
_PROBES = {
    Problem: ({"vehicle": Vehicle((Stage(**_STAGE),)), "stop_altitude": 1.0e5},),
    Vehicle: ({"stages": (Stage(**_STAGE), Stage(**_STAGE)), "payload_mass": 10.0,
               "fairing_mass": 10.0, "fairing_stage": 0},),
    Stage: (_STAGE,),
    Airframe: (_AIRFRAME,),
    Body: ({"radius": 1.0e6, "mu": 1.0e13}, {}, {"name": "moon"}),
    Atmosphere: ({}, {"model": "none"}, {"model": "isothermal"}),
    LaunchSite: ({},),
    InitialState: ({"speed": 1.0, "tower_speed": 10.0}, {"tower_height": 10.0}),
    Guidance: ({"pitch_table": ((0.0, 90.0), (10.0, 80.0))},),
    Limits: ({"max_gimbal_angle": 10.0},),
    Target: ({"altitude": 1.0e5, "speed": 10.0, "flight_path_angle": 0.0, "vx": 1.0,
              "vy": 1.0, "final_time": 10.0, "final_mass": 10.0, "inclination": 30.0,
              "semi_major_axis": 7.0e6, "eccentricity": 0.1, "raan": 0.0,
              "argument_of_perigee": 0.0},
             {"perigee_altitude": 1.0e5, "apogee_altitude": 2.0e5}),
    Verification: ({},),
}

# ------------------------------------------------------------------ reading the sources


def _section_of(cls):
    """The $defs name of a dataclass."""
    return cls.__name__


def parameters(cls):
    """``{field: description}`` from the numpydoc ``Parameters`` section of a class docstring
    (``a, b : type`` entries give both names the description), and ``{field: type text}``."""
    lines = (inspect.getdoc(cls) or "").splitlines()
    descriptions, types_ = {}, {}
    try:
        start = next(i for i in range(len(lines) - 1)
                     if lines[i].strip() == "Parameters" and set(lines[i + 1].strip()) == {"-"})
    except StopIteration:
        return descriptions, types_
    names, body = None, []

    def flush():
        if names:
            for name in names:
                descriptions[name] = " ".join(body).strip()

    for i in range(start + 2, len(lines)):
        line = lines[i]
        if line and not line[0].isspace():
            if i + 1 < len(lines) and set(lines[i + 1].strip()) == {"-"}:
                break  # the next section
            flush()
            head, _, kind = line.partition(" : ")
            names, body = [n.strip() for n in head.split(",")], []
            for name in names:
                types_[name] = kind.strip()
        elif names:
            body.append(line.strip())
    flush()
    return descriptions, types_


def _unit_in(text):
    """The first known unit opening a parenthesis or bracket of a description ("(m/s)",
    "(deg, in [0, 90])", "[kg/m^3]"), else None."""
    for token in re.findall(r"[(\[]\s*([^,;()\[\]]+?)\s*[,;)\]]", text):
        if token in _KNOWN_UNITS:
            return token
    return None


def _comment_units(cls):
    """``{field: unit}`` from ``name: type = default  # unit`` comments of a class's source."""
    units = {}
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return units
    for m in re.finditer(r"^\s+(\w+): [^=\n]+= [^#\n]+#\s*([^,\n]+)", source, re.M):
        if m.group(2).strip() in _KNOWN_UNITS:
            units[m.group(1)] = m.group(2).strip()
    return units


_RECORDED = ("finite", "positive", "non_negative", "in_range", "positive_or_inf",
             "angle_or_inf", "one_of", "table_rows", "mach_table", "text")
_MODULES = (_problem_mod, _vehicle_mod, _airframe_mod, _earth_mod, _atmosphere_mod)


@contextmanager
def _recording():
    """Record the checks the problem modules make in this thread: ``[(check, label, args)]``."""
    calls, saved, me = [], [], threading.get_ident()

    def recorder(check, original):
        def record(label, *args, **kwargs):
            if threading.get_ident() == me:
                calls.append((check, label, args[1:] if check != "text" else ()))
            return original(label, *args, **kwargs)
        return record

    for module in _MODULES:
        for check in _RECORDED:
            original = module.__dict__.get(check)
            if original is not None:
                saved.append((module, check, original))
                setattr(module, check, recorder(check, original))
    try:
        yield calls
    finally:
        for module, check, original in saved:
            setattr(module, check, original)


def recorded_checks(cls):
    """``{key: [(check, args), ...]}``: the checks building ``cls`` from its probes makes."""
    out = {}
    keys = {f.name for f in dataclasses.fields(cls)} | {a for c, a, _ in _ALIASES if c is cls}
    for kwargs in _PROBES[cls]:
        with _recording() as calls:
            cls(**kwargs)
            if cls is Stage:
                k = {n: v for n, v in kwargs.items() if n not in ("dry_mass", "propellant_mass")}
                Stage.from_wet_mass(kwargs["dry_mass"] + kwargs["propellant_mass"],
                                    kwargs["dry_mass"], **k)
        for check, label, args in calls:
            key = label.rsplit(".", 1)[-1]
            if key in keys and (check, args) not in out.setdefault(key, []):
                out[key].append((check, args))
    return out


def _kinds(annotation):
    """The parts of a field's annotation: a set of float, int, str, bool, tuple, None,
    dataclasses and ``("tuple of", cls)``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return set().union(*(_kinds(a) for a in typing.get_args(annotation)))
    if origin is tuple:
        args = typing.get_args(annotation)
        if args and dataclasses.is_dataclass(args[0]):
            return {("tuple of", args[0])}
        return {tuple}
    if annotation is type(None):
        return {None}
    return {annotation}


def _json_value(value):
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, tuple):
        return [_json_value(v) for v in value]
    return value


# ------------------------------------------------------------------ the schema


def _numeric(checks, hand, integer=False):
    """A number schema from the recorded scalar checks and the hand-written bounds."""
    s = {"type": "integer" if integer else "number"}
    for check, args in checks:
        if check == "positive":
            s["exclusiveMinimum"] = 0.0
        elif check == "non_negative" and "exclusiveMinimum" not in s:
            s["minimum"] = 0.0
        elif check == "in_range":
            lo, hi = float(args[0]), float(args[1])
            if math.isfinite(lo):
                s["minimum"] = lo
            if math.isfinite(hi):
                s["maximum"] = hi
        elif check == "positive_or_inf":
            s["exclusiveMinimum"] = 0.0
        elif check == "angle_or_inf":  # (0, 90] deg
            s["exclusiveMinimum"], s["maximum"] = 0.0, 90.0
    s.update({k: v for k, v in hand.items() if k != "columns"})
    if "exclusiveMinimum" in s and "minimum" in s:  # keep the stricter
        s.pop("minimum" if s["minimum"] <= s["exclusiveMinimum"] else "exclusiveMinimum")
    return s


#: inf (a TOML float, or "inf" in JSON): no limit.
_INF = ({"const": "inf"}, {"type": "number", "minimum": sys.float_info.max})


def _field_schema(cls, f, checks, hand):
    """The JSON Schema of one field and a short type text for the reference."""
    kinds = _kinds(typing.get_type_hints(cls)[f.name])
    nullable = None in kinds
    kinds.discard(None)
    names = {c for c, _ in checks}
    dataclass_kinds = [k for k in kinds if dataclasses.is_dataclass(k)]
    many = [k for k in kinds if isinstance(k, tuple)]
    if dataclass_kinds:
        sub = dataclass_kinds[0]
        s, text = {"$ref": f"#/$defs/{_section_of(sub)}"}, "table"
    elif many:
        sub = many[0][1]
        s = {"type": "array", "minItems": 1, "items": {"$ref": f"#/$defs/{_section_of(sub)}"}}
        text = "array of tables"
    elif kinds == {str}:
        s, text = {"type": "string"}, "string"
        enum = (list(_problem_mod.MODELS) if (cls, f.name) == (Problem, "model")  # bundled
                else list(next(a for c, a in checks if c == "one_of")[0]) if "one_of" in names
                else _doc_enum(cls, f.name))
        if enum:
            s["enum"] = enum
            text = "one of " + ", ".join(f'"{v}"' for v in enum)
        if cls is Problem and f.name == "objective":
            s["pattern"] = (r"^\s*(maximize|minimize)\s+(" + "|".join(QUANTITIES) + r")\s*$")
            text = "string: maximize or minimize <quantity>"
    elif "mach_table" in names:
        column, positive_values = (*next(a for c, a in checks if c == "mach_table"), False)[:2]
        number = _numeric([c for c in checks if c[0] != "mach_table"], hand)
        value = {"type": "number", "exclusiveMinimum" if positive_values else "minimum": 0.0}
        table = {"type": "array", "minItems": 2, "items": {
            "type": "array", "minItems": 2, "maxItems": 2,
            "prefixItems": [{"type": "number", "minimum": 0.0}, value]}}
        s = {"anyOf": [number, table]}
        text = f"number{_bounds_text(number)} or table of [mach, {column}] rows (2+)"
    elif "table_rows" in names:
        columns, row = next(a for c, a in checks if c == "table_rows")[:2]
        cells = hand.get("columns", ({},) * columns)
        s = {"type": "array", "items": {
            "type": "array", "minItems": columns, "maxItems": columns,
            "prefixItems": [{"type": "number", **c} for c in cells]}}
        text = f"array of {row} rows"
    elif kinds == {tuple} or kinds == {float, tuple}:
        number = _numeric(checks, hand)
        n = len(f.default) if isinstance(f.default, tuple) else 2
        pair = {"type": "array", "minItems": n, "maxItems": n, "items": number}
        if kinds == {tuple}:
            s, text = pair, f"[lower, upper]{_bounds_text(number, 'each')}"
        else:
            s = {"anyOf": [number, pair]}
            text = f"number{_bounds_text(number)} or [lower, upper]"
    elif kinds & {float, int}:
        integer = kinds == {int}
        s = _numeric(checks, hand, integer)
        text = ("integer" if integer else "number") + _bounds_text(s)
        if names & {"positive_or_inf", "angle_or_inf"}:
            s = {"anyOf": [s, *_INF]}
            text += " or inf"
    else:
        raise TypeError(f"{cls.__name__}.{f.name}: no schema for the annotation {kinds}")
    if nullable:  # None: left out (TOML); null in a JSON document of the problem
        s = ({**s, "type": [s["type"], "null"]} if isinstance(s.get("type"), str)
             else {"anyOf": [*s.get("anyOf", [s]), {"type": "null"}]})
    return s, text


def _bounds_text(s, each=""):
    """" > 0", " in [0, 90]", " each >= 0" or "" for a number schema's bounds."""
    lo = (("(", "> ", s["exclusiveMinimum"]) if "exclusiveMinimum" in s
          else ("[", ">= ", s["minimum"]) if "minimum" in s else None)
    hi = ((")", "< ", s["exclusiveMaximum"]) if "exclusiveMaximum" in s
          else ("]", "<= ", s["maximum"]) if "maximum" in s else None)
    lead = f" {each} " if each else " "
    if lo and hi:
        return f"{lead}in {lo[0]}{lo[2]:g}, {hi[2]:g}{hi[0]}"
    if lo or hi:
        b = lo or hi
        return f"{lead}{b[1]}{b[2]:g}"
    return ""


def _doc_enum(cls, name):
    """Values of a numpydoc set type ``{"a", "b"}``, else None."""
    kind = parameters(cls)[1].get(name, "")
    if kind.startswith("{") and kind.endswith("}"):
        return [v.strip().strip("\"'") for v in kind[1:-1].split(",")]
    return None


def _clean(text, markdown=False):
    """A docstring description as plain text (JSON) or MyST Markdown (reference)."""
    text = re.sub(r"\s*\[\d+\]_", "", text)  # citations
    if markdown:
        text = re.sub(r":(\w+):`~?([^`]+)`", r"{\1}`\2`", text)
        text = text.replace("``", "`").replace("|", "\\|")
    else:
        text = re.sub(r":\w+:`~?([^`]+)`", r"\1", text).replace("``", "")
        text = text.replace("`", "")
    return text


def field_info(cls):
    """Per key of a class: description, unit, default text, type text and JSON Schema."""
    descriptions, _ = parameters(cls)
    comments = _comment_units(cls)
    checks = recorded_checks(cls)
    info = {}
    entries = [(f, f.name) for f in dataclasses.fields(cls)]
    for c, alias, _ in _ALIASES:
        if c is cls:
            entries.append((None, alias))
    for f, name in entries:
        doc = " ".join(filter(None, (descriptions.get(name) or _DOC.get((cls, name), ""),
                                     _NOTES.get((cls, name)))))
        recorded_unit = next((a[-1] for c, a in checks.get(name, ())
                              if c in ("positive", "non_negative", "in_range", "finite",
                                       "positive_or_inf") and a and isinstance(a[-1], str)
                              and a[-1]), None)
        unit = next((u for u in (recorded_unit, _unit_in(doc) if name in descriptions else None,
                                 comments.get(name), _UNITS.get((cls, name))) if u is not None),
                    None)
        hand = _HAND.get((cls, name), {})
        if f is None:  # an alias: the field it replaces, with its own checks
            twin = next(g for g in dataclasses.fields(cls) if g.name == dict(
                (a, t) for c, a, t in _ALIASES if c is cls)[name])
            schema, type_text = _field_schema(cls, twin, checks.get(name, []), hand)
            default = None
        else:
            schema, type_text = _field_schema(cls, f, checks.get(name, []), hand)
            default = f.default  # MISSING: none, or a whole section
        info[name] = {"description": doc, "unit": unit, "default": default,
                      "loader_default": _LOADER_DEFAULTS.get((cls, name)),
                      "type": type_text, "schema": schema,
                      "required": f is not None and f.default is dataclasses.MISSING
                      and f.default_factory is dataclasses.MISSING}
    return info


def _description(item):
    parts = [_clean(item["description"]).rstrip(".") + "."] if item["description"] else []
    if item["unit"]:
        parts.append(f"Unit: {item['unit']}.")
    default = _default_text(item)
    if default:
        parts.append(f"Default: {default}.")
    return " ".join(parts)


def _default_text(item, markdown=False):
    if item["loader_default"]:
        return item["loader_default"]
    d = item["default"]
    if d is dataclasses.MISSING or item["required"]:
        return ""
    if d is None:
        return "none (free)" if not markdown else "none"
    if isinstance(d, str):
        return json.dumps(d)
    return json.dumps(_json_value(d)).replace('"', "")


def problem_schema():
    """The JSON Schema (draft 2020-12) of a problem file, as a dict."""
    defs = {}
    for header, cls, what in SECTIONS:
        info = field_info(cls)
        props = {}
        for name, item in info.items():
            s = dict(item["schema"])
            s["description"] = _description(item)
            if item["default"] is not dataclasses.MISSING and not item["loader_default"] \
                    and not item["required"] and item["default"] is not None:
                s["default"] = _json_value(item["default"])
            props[name] = s
        d = {"type": "object", "title": header,
             "description": f"{header}: {what}. {_clean(_summary(cls))}".strip(),
             "properties": props, "additionalProperties": False}
        required = [n for n, item in info.items() if item["required"]]
        for c, alias, twin in _ALIASES:
            if c is cls and twin in required:
                required.remove(twin)
                d["oneOf"] = [{"required": [twin]}, {"required": [alias]}]
        if required:
            d["required"] = required
        defs[_section_of(cls)] = d
    top = defs.pop(_section_of(Problem))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            **top, "title": "ascent_opt problem file",
            "description": "A problem file of ascent_opt (TOML; also the problem block of its "
                           "JSON results). SI units, angles in degrees. Generated from the "
                           "problem dataclasses by python -m ascent_opt.schema.",
            "$defs": defs}


def _summary(cls):
    """The first paragraph of a class docstring."""
    return (inspect.getdoc(cls) or "").split("\n\n")[0].replace("\n", " ")


def schema_json():
    """The schema as the committed file's text."""
    return json.dumps(problem_schema(), indent=2, ensure_ascii=False) + "\n"


# ------------------------------------------------------------------ the Markdown reference


def reference_markdown():
    """The problem-file reference: one table per section (field, type, unit, default,
    meaning), MyST Markdown for the docs."""
    out = ["<!-- Generated by python -m ascent_opt.schema --markdown; do not edit. -->", ""]
    for header, cls, what in SECTIONS:
        title = header if header != "top level" else "Top level"
        out += [f"### `{title}`" if header != "top level" else f"### {title}", "",
                f"{what[0].upper()}{what[1:]}. {_clean(_summary(cls), True)}", "",
                "| field | type | unit | default | meaning |", "|---|---|---|---|---|"]
        for name, item in field_info(cls).items():
            default = "required" if item["required"] else _default_text(item, True)
            if name == "wet_mass":
                default = "(instead of propellant_mass)"
            numeric = item["type"].startswith(("number", "integer", "[lower"))
            unit = (item["unit"] or "-") if numeric else ""
            row = [f"`{name}`", item["type"].replace("|", "\\|"), unit.replace("^", "\\^"),
                   f"`{default}`" if default and default[0] in "[\"0123456789-i" else default,
                   _clean(item["description"], True)]
            out.append("| " + " | ".join(row) + " |")
        out.append("")
    return "\n".join(out)


# ------------------------------------------------------------------ command line


def main(argv=None):
    """``python -m ascent_opt.schema [--check] [--markdown FILE]``: write (or check) the
    problem-file schema and reference; the exit status."""
    parser = argparse.ArgumentParser(prog="python -m ascent_opt.schema",
                                     description="Write the problem-file JSON Schema (package "
                                                 "data) and optionally its Markdown reference.")
    parser.add_argument("--out", type=Path, default=SCHEMA_PATH, help="schema file to write")
    parser.add_argument("--markdown", type=Path, help="also write the Markdown reference here")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if a file differs from the generated text")
    args = parser.parse_args(argv)
    files = [(args.out, schema_json())]
    if args.markdown:
        files.append((args.markdown, reference_markdown()))
    stale = []
    for path, text in files:
        if args.check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(path)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    for path in stale:
        print(f"{path} is not up to date: run python -m ascent_opt.schema"
              + (f" --markdown {args.markdown}" if args.markdown else ""), file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
