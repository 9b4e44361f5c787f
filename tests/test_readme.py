"""The README is a tutorial that works: its first Python block runs, its picture and links
exist, and its first command block is the one CI runs (.ci/run)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
CI_COMMANDS = [
    'pip install -e . && ascent-opt simulate two_stage',
    'pip install -e ".[test]" && ruff check . && pytest',
]


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", README, re.S)


def test_first_command_block_is_what_ci_runs():
    assert README.startswith("# ascent_opt\n\n```bash\n")  # the commands come first
    commands = [line.split("#")[0].strip() for line in blocks("bash")[0].splitlines()]
    assert commands == CI_COMMANDS
    ci = (ROOT / ".ci" / "run").read_text()
    for command in CI_COMMANDS:
        assert command in ci


def test_first_python_block_runs(tmp_path, monkeypatch, capsys):
    """The API example, executed as written in a scratch directory (it saves a PNG and a CSV)."""
    code = blocks("python")[0]
    assert 10 <= len(code.strip().splitlines()) <= 20
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "free steering" in out and "best gravity turn" in out and "hand-picked" in out
    best, result = namespace["best"], namespace["result"]
    assert best.objective == pytest.approx(5102.4, abs=5.0)  # the comment's claim
    assert best.final_time == pytest.approx(288.0, abs=5.0)
    totals = [r.losses["total_loss"] for r in result.rows]
    assert totals == sorted(totals)
    assert (tmp_path / "ascent200.png").read_bytes().startswith(b"\x89PNG")
    assert (tmp_path / "ascent200.csv").read_text().startswith("# ascent_opt.result")


def test_picture_and_links_exist():
    targets = re.findall(r"\]\(([^)#]+)\)", README)
    assert "docs/dashboard.png" in targets
    for target in targets:
        if "://" not in target:
            assert (ROOT / target).exists(), target
    png = (ROOT / "docs" / "dashboard.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 50_000
    for name in ("01_gravity_turn", "02_losses", "03_optimal_vs_gravity_turn", "04_staging",
                 "05_explore"):
        assert f"notebooks/{name}.py" in targets
    assert "ascent-opt compare" in README  # the command examples include compare


def test_user_model_block_runs(monkeypatch, tmp_path):
    """The README's own-model example defines, solves and verifies a model."""
    from ascent_opt.models import dynamics

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(dynamics, "MODELS", dict(dynamics.MODELS))
    monkeypatch.setattr(dynamics, "DEFAULTS", dict(dynamics.DEFAULTS))
    code = blocks("python")[1]
    namespace = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), namespace)
    sol = namespace["sol"]
    assert sol.success and sol.problem.model == "my_plane"
    assert sol.objective == pytest.approx(5102.1, abs=1.0)  # as the Cartesian model
