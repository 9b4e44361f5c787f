"""Running a tool as a subprocess and reading its JSON result (shared by the benchmarks)."""

import json
import os
import subprocess
import time

TIMED_OUT = "timed out after"


def last_json(text):
    """The JSON document on stdout: all of it (the CLI's, indented) or its last JSON line
    (the peers print one line after any other output)."""
    try:
        doc = json.loads(text)
        if isinstance(doc, dict):
            return doc
    except json.JSONDecodeError:
        pass
    for line in reversed(text.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                continue
    return None


def run_process(cmd, cwd, timeout, env=None, stderr_lines=1):
    """Run ``cmd`` with extra ``env`` variables; return ``(json document or None, wall s,
    error or None)``, the error holding the last ``stderr_lines`` of stderr."""
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                           env=dict(os.environ, **(env or {})), check=False)
    except subprocess.TimeoutExpired:
        return None, time.perf_counter() - t0, f"{TIMED_OUT} {timeout:.0f} s"
    wall = time.perf_counter() - t0
    doc = last_json(p.stdout)
    if doc is None:
        tail = "\n    ".join(p.stderr.strip().splitlines()[-stderr_lines:]) or "(stderr empty)"
        return None, wall, f"exit {p.returncode}, no JSON on stdout: {tail[:2000]}"
    return doc, wall, None
