"""Fuzzing the input layer: a mutated problem is either a valid Problem or a ProblemError.

Hypothesis, derandomized (the same examples every run), replaces one leaf (or adds one key) of
a bundled problem's dict with JSON-ish junk, and feeds small TOML snippets to ``load_problem``.
Nothing here solves or simulates; an accepted problem must also hash, pickle and survive the
``to_dict`` round trip, which is what the CLI and the result files rely on.
"""

import copy
import math
import pickle
import re
import tomllib
from dataclasses import fields

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ascent_opt.problem import (
    _SECTIONS,
    Problem,
    load_problem,
    problem_from_dict,
    resolve_problem_path,
    to_dict,
)
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

BASES = {name: tomllib.loads(resolve_problem_path(name).read_text(encoding="utf-8"))
         for name in ("ascent200", "two_stage", "two_stage_leo", "lecture_drag_tw2")}

FUZZ = settings(derandomize=True, max_examples=200, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])

NUMBERS = st.one_of(
    st.sampled_from([0, 1, -1, 0.0, -0.0, 0.5, 1e-300, 1e308, -1e308, math.nan, math.inf,
                     -math.inf, 10**400, -(10**400), 2**63]),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
)
SCALARS = st.one_of(
    NUMBERS, st.booleans(), st.none(),
    st.sampled_from(["", "inf", "nan", "1", "flat", "round", "maximize final_mass"]),
    st.text(max_size=20),
)
#: JSON-ish values: scalars, lists (rows of pairs among them) and small tables.
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=8), inner, max_size=3)),
    max_leaves=8,
)


def leaf_paths(node, path=()):
    """Every path to a value in a nested dict/list, tables and arrays included."""
    if path:
        yield path
    if isinstance(node, dict):
        for key, value in node.items():
            yield from leaf_paths(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from leaf_paths(value, (*path, i))


PATHS = sorted({(name, p) for name, base in BASES.items() for p in leaf_paths(base)}, key=repr)

#: Keys a problem may have but the bundled files leave out: the fuzz sets these too.
OPTIONAL_KEYS = sorted(
    {(f.name,) for f in fields(Problem) if f.name not in _SECTIONS and f.name != "vehicle"}
    | {(section, f.name) for section, cls in _SECTIONS.items() for f in fields(cls)}
    | {("vehicle", f.name) for f in fields(Vehicle) if f.name != "stages"}
    | {("vehicle", "stages", 0, f.name) for f in fields(Stage)}
    | {("vehicle", "stages", 0, "wet_mass"), ("unknown_key",)}
)


def put(data, path, value):
    node = data
    for key in path[:-1]:
        node = node[key] if isinstance(node, list) else node.setdefault(key, {})
        if not isinstance(node, (dict, list)):
            return
    node[path[-1]] = value


def accepted_or_refused(data):
    """problem_from_dict(data) is a usable Problem or raises a one-line ProblemError."""
    try:
        problem = problem_from_dict(data)
    except ProblemError as e:
        assert "\n" not in str(e), str(e)[:200]
        return
    assert isinstance(problem, Problem)
    hash(problem)
    assert pickle.loads(pickle.dumps(problem)) == problem
    assert problem_from_dict(to_dict(problem)) == problem


def get(data, path):
    for key in path:
        data = data[key]
    return data


#: Factors a numeric leaf is scaled by: sign flips, zero, near-limits, overflow.
SCALES = st.sampled_from([0.0, -1.0, 0.5, 0.99, 1.01, 2.0, 10.0, 1e-9, 1e9, 1e300, math.nan])


@FUZZ
@given(st.sampled_from(PATHS), st.data())
def test_a_leaf_replaced_by_junk_is_accepted_or_refused(where, data):
    """Half the time junk, half the time (for numbers) the value scaled: mostly still valid."""
    name, path = where
    problem = copy.deepcopy(BASES[name])
    old = get(problem, path)
    numeric = isinstance(old, (int, float)) and not isinstance(old, bool)
    if numeric and data.draw(st.booleans()):
        value = old * data.draw(SCALES)
    else:
        value = data.draw(VALUES)
    put(problem, path, value)
    accepted_or_refused(problem)


@FUZZ
@given(st.sampled_from(sorted(BASES)), st.sampled_from(OPTIONAL_KEYS), VALUES)
def test_a_key_set_to_junk_is_accepted_or_refused(name, path, value):
    data = copy.deepcopy(BASES[name])
    put(data, path, value)
    accepted_or_refused(data)


TOML_VALUES = st.one_of(
    st.sampled_from(["0", "-1", "1e400", "nan", "inf", "-inf", "true", '"x"', "[]", "[1, 2]",
                     "[1, 2, 3]", "[[1, 2], [3, 4]]", "{}", "{a = 1}", "1979-05-27",
                     "0x" + "f" * 80, "9" * 5000, "[" * 3000, "{a = " * 3000, '"""', "'",
                     "= 1"]),
    st.integers().map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.text(max_size=12),
)
TOP_KEYS = sorted({f.name for f in fields(Problem)} | {"colour", "a.b", '"quoted"'})
SECTION_KEYS = sorted({(s, f.name) for s, cls in _SECTIONS.items() for f in fields(cls)})
SNIPPET_BASE = resolve_problem_path("ascent200").read_text(encoding="utf-8")


def set_line(text, start, stop, key, value):
    """``text`` with ``key = value`` set between offsets start and stop (replacing the key's
    line there, or inserted at start)."""
    line = re.compile(rf"^{re.escape(key)}\s*=.*$", re.MULTILINE)
    found = line.search(text, start, stop)
    if found:
        return f"{text[:found.start()]}{key} = {value}{text[found.end():]}"
    return f"{text[:start]}{key} = {value}\n{text[start:]}"


@st.composite
def toml_snippets(draw):
    """ascent200's file with one top-level or section key set to a TOML value, or raw text."""
    kind = draw(st.sampled_from(["top", "section", "section", "raw"]))
    value = draw(TOML_VALUES)
    base = SNIPPET_BASE
    if kind == "top":
        first_table = base.index("\n[") + 1
        return set_line(base, 0, first_table, draw(st.sampled_from(TOP_KEYS)), value)
    if kind == "section":
        section, key = draw(st.sampled_from(SECTION_KEYS))
        header = re.search(rf"^\[{section}\][^\n]*\n", base, re.MULTILINE)
        if header is None:
            return f"{base}\n[{section}]\n{key} = {value}\n"
        following = re.compile(r"^\[", re.MULTILINE).search(base, header.end())
        return set_line(base, header.end(), following.start() if following else len(base),
                        key, value)
    return draw(st.text(max_size=40)) + value


@FUZZ
@given(toml_snippets())
def test_toml_snippets_load_or_are_refused(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "snippet.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        problem = load_problem(path)
    except ProblemError as e:
        assert "\n" not in str(e), str(e)[:200]
        return
    assert isinstance(problem, Problem)
    hash(problem)
