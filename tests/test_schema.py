"""The problem-file JSON Schema (``ascent_opt/schemas/problem.schema.json``) and its Markdown
reference (``docs/guide/problem-reference.md``) are generated from the problem dataclasses,
up to date, accept every bundled problem, reject bad files, cover every field and state only
bounds the dataclasses enforce."""

import copy
import dataclasses
import json
import math
import tomllib
import typing
from pathlib import Path

import pytest

from ascent_opt import schema
from ascent_opt.problem import (
    PROBLEMS_DIR,
    Problem,
    bundled_problems,
    load_problem,
    problem_from_dict,
    to_dict,
)
from ascent_opt.validation import ProblemError

jsonschema = pytest.importorskip(
    "jsonschema", reason="jsonschema is not installed (it is in the test extra): the "
    "schema's validation tests need it")

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "docs" / "guide" / "problem-reference.md"
SCHEMA = schema.problem_schema()
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def errors(data):
    return [f"{e.json_path}: {e.message}" for e in VALIDATOR.iter_errors(data)]


def bundled(name):
    return tomllib.loads((PROBLEMS_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def test_schema_is_valid_draft_2020_12():
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


def test_committed_schema_is_the_generated_one():
    assert schema.SCHEMA_PATH.read_text(encoding="utf-8") == schema.schema_json(), (
        "run: python -m ascent_opt.schema --markdown docs/guide/problem-reference.md")


def test_committed_reference_is_the_generated_one():
    if not REFERENCE.exists():
        pytest.skip("no docs/ beside the package (an installed copy)")
    assert REFERENCE.read_text(encoding="utf-8") == schema.reference_markdown(), (
        "run: python -m ascent_opt.schema --markdown docs/guide/problem-reference.md")


def test_check_mode_reports_a_stale_file(tmp_path, capsys):
    stale = tmp_path / "problem.schema.json"
    stale.write_text("{}\n")
    assert schema.main(["--out", str(stale), "--check"]) == 1
    assert "not up to date" in capsys.readouterr().err
    assert schema.main(["--out", str(stale)]) == 0
    assert schema.main(["--out", str(stale), "--check"]) == 0


@pytest.mark.parametrize("name", bundled_problems())
def test_every_bundled_problem_validates(name):
    assert errors(bundled(name)) == []


@pytest.mark.parametrize("name", bundled_problems())
def test_the_json_document_of_every_bundled_problem_validates(name):
    """``to_dict`` (the problem block of the JSON results: nulls, "inf") passes too."""
    data = json.loads(json.dumps(to_dict(load_problem(name))))
    assert errors(data) == []


def _bad(name, edit):
    data = copy.deepcopy(bundled(name))
    edit(data)
    return data


@pytest.mark.parametrize("edit, where", [
    (lambda d: d.update(stop_altitud=1e5), "$"),  # unknown top-level key
    (lambda d: d["vehicle"]["stages"][0].update(isp=300.0), "$.vehicle.stages[0]"),
    (lambda d: d["limits"].update(max_q=1.0), "$.limits"),
    (lambda d: d["vehicle"]["stages"][0]["airframe"].update(x_cp=1.0),
     "$.vehicle.stages[0].airframe"),
    (lambda d: d["vehicle"]["stages"][0].update(dry_mass="8000 kg"),  # wrong type
     "$.vehicle.stages[0].dry_mass"),
    (lambda d: d["limits"].update(max_load_factor=[7.0]), "$.limits.max_load_factor"),
    (lambda d: d.update(model="spherical"), "$.model"),  # not an enum member
    (lambda d: d.update(objective="maximize payload"), "$.objective"),
    (lambda d: d["vehicle"]["stages"][0].update(dry_mass=-1.0),  # below a stated minimum
     "$.vehicle.stages[0].dry_mass"),
    (lambda d: d["vehicle"]["stages"][0].update(propellant_mass=0.0),
     "$.vehicle.stages[0].propellant_mass"),
    (lambda d: d["vehicle"].update(payload_mass=-3000.0), "$.vehicle.payload_mass"),
    (lambda d: d["guidance"].update(throttle=1.5), "$.guidance.throttle"),
    (lambda d: d["vehicle"]["stages"][0].update(drag_coefficient=[[0.0, 0.3]]),
     "$.vehicle.stages[0].drag_coefficient"),
    (lambda d: d["vehicle"]["stages"][0].pop("thrust_vac"), "$.vehicle.stages[0]"),
    (lambda d: d["vehicle"]["stages"][0].update(wet_mass=93000.0),  # both masses
     "$.vehicle.stages[0]"),
    (lambda d: d.pop("vehicle"), "$"),
])
def test_bad_files_are_rejected(edit, where):
    found = errors(_bad("two_stage", edit))
    assert found, "the schema accepted a bad file"
    assert any(e.startswith(where + ":") for e in found), found


@pytest.mark.parametrize("edit", [
    lambda d: d.update(stop_altitud=1e5),
    lambda d: d["vehicle"]["stages"][0].update(dry_mass="8000 kg"),
    lambda d: d["vehicle"]["stages"][0].update(dry_mass=-1.0),
    lambda d: d["guidance"].update(throttle=1.5),
    lambda d: d.update(model="spherical"),
])
def test_what_the_schema_rejects_the_loader_rejects(edit):
    with pytest.raises(ProblemError):
        problem_from_dict(_bad("two_stage", edit))


def test_wet_mass_instead_of_propellant_mass_validates():
    data = bundled("two_stage")
    stage = data["vehicle"]["stages"][0]
    stage["wet_mass"] = stage.pop("propellant_mass") + stage["dry_mass"]
    assert errors(data) == []


def _sections():
    """(dataclass, $defs entry) of every section of the schema, the top level included."""
    out = []
    for _, cls, _ in schema.SECTIONS:
        out.append((cls, SCHEMA if cls is Problem else SCHEMA["$defs"][cls.__name__]))
    return out


def _reachable(cls, seen=None):
    """Every dataclass a Problem holds, found from the field annotations."""
    seen = set() if seen is None else seen
    if cls in seen:
        return seen
    seen.add(cls)
    for f in dataclasses.fields(cls):
        for kind in schema._kinds(typing.get_type_hints(cls)[f.name]):
            sub = kind[1] if isinstance(kind, tuple) else kind
            if dataclasses.is_dataclass(sub):
                _reachable(sub, seen)
    return seen


def test_every_dataclass_of_a_problem_is_a_section():
    assert _reachable(Problem) == {cls for _, cls, _ in schema.SECTIONS}


@pytest.mark.parametrize("cls, section", _sections(), ids=[c.__name__ for c, _ in _sections()])
def test_every_field_is_in_the_schema_with_a_description(cls, section):
    assert section["additionalProperties"] is False
    props = section["properties"]
    names = [f.name for f in dataclasses.fields(cls)]
    aliases = [a for c, a, _ in schema._ALIASES if c is cls]
    assert sorted(props) == sorted(names + aliases)
    for name in names:
        description = props[name]["description"]
        assert len(description) > 10, f"{cls.__name__}.{name} has no meaning"


@pytest.mark.parametrize("cls", [cls for _, cls, _ in schema.SECTIONS], ids=lambda c: c.__name__)
def test_every_number_has_a_unit_or_is_dimensionless_by_name(cls):
    """A number field's unit comes from its docstring, its check or its comment; one with none
    is listed as dimensionless in ``_UNITS`` or named so by its docstring's description."""
    for name, item in schema.field_info(cls).items():
        if item["type"].startswith(("number", "integer", "[lower")) and item["unit"] is None:
            dimensionless = ("over g0", "relative", "fraction", "throttle", "coefficient",
                             "c_d", "c_n_alpha", "eccentricity", "index", "refinements")
            assert any(w in (item["description"] + name).lower() for w in dimensionless), (
                f"{cls.__name__}.{name}: give its unit in the docstring (or _UNITS)")


@pytest.mark.parametrize("cls", [cls for _, cls, _ in schema.SECTIONS], ids=lambda c: c.__name__)
def test_docstring_units_agree_with_the_checks(cls):
    descriptions, _ = schema.parameters(cls)
    checks = schema.recorded_checks(cls)
    for name, text in descriptions.items():
        doc_unit = schema._unit_in(text)
        said = {a[-1] for c, a in checks.get(name, ()) if a and isinstance(a[-1], str)
                and c in ("positive", "non_negative", "in_range", "finite", "positive_or_inf")
                and a[-1]}
        multi = sum(1 for other in descriptions.values() if other == text) > 1
        if doc_unit and said and not multi:
            assert said == {doc_unit}, f"{cls.__name__}.{name}: docstring {doc_unit}, check {said}"


def _scalar_bounds(prop):
    """The number schema of a property (the first number branch), or None."""
    for s in (prop, *prop.get("anyOf", ())):
        if s.get("type") in ("number", "integer", ["number", "null"], ["integer", "null"]):
            return s
    return None


def _violations(bounds):
    """Values just outside each bound a number schema states."""
    for key, sign in (("minimum", -1), ("maximum", 1)):
        if key in bounds:
            x = bounds[key]
            yield key, x + sign * max(1e-6, abs(x) * 1e-6)
    if "exclusiveMinimum" in bounds:
        yield "exclusiveMinimum", bounds["exclusiveMinimum"]
    if "exclusiveMaximum" in bounds:
        yield "exclusiveMaximum", bounds["exclusiveMaximum"]


def _bounded():
    for cls, section in _sections():
        for name, prop in section["properties"].items():
            if name in [a for c, a, _ in schema._ALIASES if c is cls]:
                continue
            bounds = _scalar_bounds(prop)
            for key, value in _violations(bounds or {}):
                yield pytest.param(cls, name, value, id=f"{cls.__name__}.{name}.{key}")


@pytest.mark.parametrize("cls, name, value", list(_bounded()))
def test_every_stated_bound_is_enforced_by_the_dataclass(cls, name, value):
    """The schema never refuses what the loader accepts at a bound: a value just outside a
    stated minimum or maximum raises a ProblemError that names the field."""
    base = dict(schema._PROBES[cls][0])
    kind = type(base.get(name, getattr(cls, name, 0.0)))
    if kind is int and not math.isclose(value, round(value)):
        value = math.floor(value) if value < 0 else math.ceil(value)
    base[name] = int(value) if kind is int else value
    with pytest.raises(ProblemError, match=name):
        cls(**base)


@pytest.mark.parametrize("cls, section", _sections(), ids=[c.__name__ for c, _ in _sections()])
def test_enums_are_what_the_dataclass_accepts(cls, section):
    for name, prop in section["properties"].items():
        for value in prop.get("enum", ()):
            if cls is Problem:
                continue  # the model, steering and gravity names: the bundled files use them
            cls(**{**schema._PROBES[cls][0], name: value})
        if "enum" in prop:
            with pytest.raises(ProblemError, match=name):
                cls(**{**schema._PROBES[cls][0], name: "no-such-name"})


def test_reference_has_a_table_per_section_and_a_row_per_field():
    text = schema.reference_markdown()
    for header, cls, _ in schema.SECTIONS:
        assert (f"### `{header}`" in text) or header == "top level"
        for f in dataclasses.fields(cls):
            assert f"| `{f.name}` |" in text
