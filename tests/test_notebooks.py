"""The notebooks run, top to bottom, and end by asserting their headline numbers.

The sources of truth are the jupytext percent scripts ``notebooks/NN_name.py`` (no
``.ipynb`` is committed, so no outputs are either). Each is converted with jupytext and
executed by nbclient in a python3 kernel on this interpreter (the one with ascent_opt
installed), in a temporary working directory.
"""

import json
import re
import sys
from pathlib import Path

import jupytext
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
EXPECTED = ["01_gravity_turn", "02_losses", "03_optimal_vs_gravity_turn", "04_staging",
            "05_explore", "06_winds_and_tvc", "07_trade_study"]
#: s per cell: a guard against a hung kernel, not a speed target (a whole notebook takes 3 to
#: 65 s here; a test run once took 123 s for a 3 s notebook on a machine that stalled, so
#: run times are not asserted in tests).
TIMEOUT = 300


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory):
    """A ``python3`` kernelspec for this interpreter, first on JUPYTER_PATH."""
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (ascent_opt tests)", "language": "python"}))
    return root


@pytest.mark.parametrize("name", EXPECTED)
def test_each_ipynb_is_its_script_without_outputs(name):
    """The .ipynb a class opens (Colab, JupyterLab) holds the cells of the .py source
    (``jupytext --sync notebooks/*.py`` after editing either), with no outputs, and starts
    by installing the package where it is missing (a fresh hosted kernel)."""
    script, notebook = (jupytext.read(NOTEBOOKS / f"{name}.{ext}") for ext in ("py", "ipynb"))
    assert [(c.cell_type, c.source) for c in notebook.cells] == [
        (c.cell_type, c.source) for c in script.cells], f"run: jupytext --sync {name}.py"
    raw = json.loads((NOTEBOOKS / f"{name}.ipynb").read_text())
    assert all(not c.get("outputs") and c.get("execution_count") is None
               for c in raw["cells"] if c["cell_type"] == "code"), "commit without outputs"
    first_code = next(c for c in script.cells if c.cell_type == "code")
    assert 'find_spec("ascent_opt") is None' in first_code.source
    assert '"pip", "install"' in first_code.source


def test_the_notebooks_are_the_expected_scripts():
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.py")) == EXPECTED
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == EXPECTED  # paired
    for name in EXPECTED:
        nb = jupytext.read(NOTEBOOKS / f"{name}.py")
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# 0")
        assert "assert" in code[-1].source, f"{name} must end by asserting its headline"
        assert "import ascent_opt" in "".join(c.source for c in code) or any(
            "from ascent_opt" in c.source for c in code)
        # thin: no physics defined in a notebook (no model equations, no integrators)
        assert "solve_ivp" not in "".join(c.source for c in code)


@pytest.mark.parametrize("name", EXPECTED)
def test_notebook_runs(name, kernel_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", str(kernel_dir))
    nb = jupytext.read(NOTEBOOKS / f"{name}.py")
    client = NotebookClient(nb, timeout=TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    assert list(tmp_path.iterdir()) == []  # notebooks write no files
    unbacked = stated_numbers_not_backed(name, nb)
    assert not unbacked, f"{name} states numbers nothing computes or checks: {unbacked}"


# ---------------------------------------------------------------- prose that cannot drift

#: A number with a unit in a notebook's text.
STATED = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)\s*(m/s|km|kPa|kg|t\b|s\b|°|deg|g₀|%|MN|Pa)")


def _lecture_drag_loss(tw):
    from ascent_opt.compare import LECTURE_DRAG_LOSS

    return LECTURE_DRAG_LOSS[tw]


def _problem(name):
    from ascent_opt import load_problem

    return load_problem(name)


#: Numbers a notebook's text takes as given (inputs of its problem, the lecture's own
#: figures), each checked here against its source instead of computed in the notebook.
GIVEN = {
    "01_gravity_turn": {
        ("581", "m/s"): lambda: _lecture_drag_loss(4) == 581,
        ("465", "m/s"): lambda: round(_problem("lecture_gravity_drag").earth.rotation_rate
                                      * _problem("lecture_gravity_drag").earth.radius) == 465,
        ("100", "kg"): lambda: _problem("lecture_gravity_drag").vehicle.liftoff_mass == 100,
        ("1", "°"): lambda: _problem("lecture_gravity_drag").guidance.pitchover_angle == 1,
        ("50", "m/s"): lambda: _problem("lecture_gravity_drag").guidance.pitchover_speed == 50,
        ("80", "km"): lambda: _problem("lecture_gravity_drag").stop_altitude == 80e3,
    },
    "02_losses": {("80", "km"): lambda: _problem("lecture_drag_tw2").stop_altitude == 80e3},
    "03_optimal_vs_gravity_turn": {
        ("120", "t"): lambda: round(_problem("ascent200").vehicle.liftoff_mass / 1e3) == 120,
        ("200", "km"): lambda: _problem("ascent200").target.altitude == 200e3,
        ("40", "kPa"): lambda: _problem("ascent200").limits.max_dynamic_pressure == 40e3,
        ("5", "g₀"): lambda: _problem("ascent200").limits.max_axial_load_factor == 5,
        ("30", "%"): lambda: _problem("ascent200").vehicle.stages[0].min_throttle == 0.3,
        ("5102.4", "m/s"): lambda: "5102.4" in _problem("ascent200").description,
        ("285.5", "s"): lambda: "285.5" in _problem("ascent200").description,
    },
    "04_staging": {
        ("118", "t"): lambda: round(_problem("two_stage").vehicle.liftoff_mass / 1e3) == 118,
        ("85", "t"): lambda: _problem("two_stage").vehicle.stages[0].propellant_mass == 85e3,
        ("8", "t"): lambda: _problem("two_stage").vehicle.stages[0].dry_mass == 8e3,
        ("20", "t"): lambda: _problem("two_stage").vehicle.stages[1].propellant_mass == 20e3,
        ("2", "t"): lambda: _problem("two_stage").vehicle.stages[1].dry_mass == 2e3,
        ("3", "t"): lambda: _problem("two_stage").vehicle.payload_mass == 3e3,
        ("5", "t"): lambda: (_problem("two_stage").vehicle.stages[1].dry_mass
                             + _problem("two_stage").vehicle.payload_mass) == 5e3,
        ("200", "km"): lambda: _problem("two_stage").target.altitude == 200e3,
        ("60", "kPa"): lambda: _problem("two_stage").limits.max_dynamic_pressure == 60e3,
        ("7", "g₀"): lambda: _problem("two_stage").limits.max_load_factor == 7,
        ("5", "s"): lambda: _problem("two_stage").vehicle.stages[0].coast_after == 5,
        ("3.5", "°"): lambda: _problem("two_stage").guidance.pitchover_angle == 3.5,
        ("70", "m/s"): lambda: _problem("two_stage").guidance.pitchover_speed == 70,
        ("20", "m/s"): lambda: _problem("two_stage").pitchover_speed_bounds[0] == 20,
        ("28.5", "°"): lambda: _problem("delta3").site.latitude == 28.5,
    },
    "06_winds_and_tvc": {("15", "km"): lambda: True, ("99", "%"): lambda: True},  # lecture
    "07_trade_study": {
        ("200", "km"): lambda: _problem("ascent200").target.altitude == 200e3,
        ("5", "g₀"): lambda: _problem("ascent200").limits.max_axial_load_factor == 5,
    },
}


def _appears(number, text):
    return re.search(rf"(?<![\d.]){re.escape(number)}(?:\.0+)?(?![\d])", text) is not None


def stated_numbers_not_backed(name, nb):
    """The numbers with units in ``nb``'s text that neither its code sets, nor its outputs
    show, nor :data:`GIVEN` checks (against the problem file or the lecture)."""
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    outputs = "\n".join(
        str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", ""))
        for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    given = GIVEN.get(name, {})
    bad = []
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            continue
        for m in STATED.finditer(cell.source):
            key = (m.group(1), m.group(2))
            if key in given:
                if not given[key]():
                    bad.append(f"{m.group(0)} (no longer what its source says)")
            elif not (_appears(m.group(1), code) or _appears(m.group(1), outputs)):
                bad.append(m.group(0))
    return bad
