"""Bad input on the command line: about 120 wrong invocations and mutated problem, wind,
study and store files, each run as ``python -m ascent_opt ...`` and sorted by what it
printed:

- clear: exit 2 and one stderr line that names the field, flag or file at fault;
- usage: exit 2 from the argument parser (its usage line and an ``error:`` line);
- traceback: "Traceback" on stderr (listed);
- other: anything else (listed: an exit status other than 2, several lines, a line that
  names nothing given, or a run that did not end within the time allowed).

Run by hand (about 2 minutes)::

    PYTHONPATH=. python benchmarks/audit_cli.py [-v]
"""

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ascent_opt.problem import resolve_problem_path

TIMEOUT = 60.0          # s a run may take
MEMORY = 3 * 1024 ** 3  # bytes of address space a run may use (/dev/zero must not fill RAM)


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def mutate(text, old, new, count=1):
    """``text`` with the first ``count`` occurrences of the regex ``old`` replaced; the
    mutation must apply (a stale pattern would test nothing)."""
    out, n = re.subn(old, new, text, count=count, flags=re.M)
    if n == 0:
        raise SystemExit(f"mutation {old!r} does not apply")
    return out


def problem_mutations(base):
    """``[(label, file text or bytes, what the error must name), ...]`` of ascent200."""
    m = [
        ("negative dry mass", mutate(base, r"^dry_mass = .*$", "dry_mass = -1.0"), "dry_mass"),
        ("thrust as text", mutate(base, r"^thrust_vac = .*$", 'thrust_vac = "big"'),
         "thrust_vac"),
        ("isp NaN", mutate(base, r"^isp_vac = .*$", "isp_vac = nan"), "isp_vac"),
        ("propellant inf", mutate(base, r"^propellant_mass = .*$", "propellant_mass = inf"),
         "propellant_mass"),
        ("reference area -1", mutate(base, r"^reference_area = .*$", "reference_area = -1.0"),
         "reference_area"),
        ("negative Cd", mutate(base, r"^drag_coefficient = .*$", "drag_coefficient = -0.5"),
         "drag_coefficient"),
        ("dry mass a list", mutate(base, r"^dry_mass = .*$", "dry_mass = [1.0, 2.0]"),
         "dry_mass"),
        ("dry mass a table", mutate(base, r"^dry_mass = .*$", "dry_mass = {a = 1}"),
         "dry_mass"),
        ("dry mass a date", mutate(base, r"^dry_mass = .*$", "dry_mass = 1979-05-27"),
         "dry_mass"),
        ("dry mass 10^400", mutate(base, r"^dry_mass = .*$", "dry_mass = 1" + "0" * 400),
         "dry_mass"),
        ("dry mass true", mutate(base, r"^dry_mass = .*$", "dry_mass = true"), "dry_mass"),
        ("unknown stage key", mutate(base, r"^dry_mass = (.*)$", "dry_mass = \\1\ndry_mas = 1.0"),
         "dry_mas"),
        ("unknown table", base + "\n[foo]\nbar = 1\n", "foo"),
        ("unknown limits key", mutate(base, r"^\[limits\]$", "[limits]\nmax_q = 1.0"), "max_q"),
        ("negative q limit", mutate(base, r"^max_dynamic_pressure = .*$",
                                    "max_dynamic_pressure = -1.0"), "max_dynamic_pressure"),
        ("pitchover speed text", mutate(base, r"^pitchover_speed = .*$",
                                        'pitchover_speed = "fast"'), "pitchover_speed"),
        ("pitchover angle 1e308", mutate(base, r"^pitchover_angle = .*$",
                                         "pitchover_angle = 1e308"), "pitchover_angle"),
        ("program unknown", mutate(base, r'^program = .*$', 'program = "zigzag"'), "program"),
        ("throttle 2", mutate(base, r"^throttle = .*$", "throttle = 2.0"), "throttle"),
        ("throttle -0", mutate(base, r"^throttle = .*$", "throttle = -0.0"), "throttle"),
        ("gimbal range negative", mutate(base, r"^gimbal_range = .*$", "gimbal_range = -6.0"),
         "gimbal_range"),
        ("cg NaN", mutate(base, r"^cg_full = .*$", "cg_full = nan"), "cg_full"),
        ("unknown airframe key", mutate(base, r"^\[vehicle\.stages\.airframe\]$",
                                        "[vehicle.stages.airframe]\nwingspan = 3.0"),
         "wingspan"),
        ("no stages", re.sub(r"(?ms)^\[\[vehicle\.stages\]\].*", "", base), "stage"),
        ("stages not an array", re.sub(r"(?ms)^\[\[vehicle\.stages\]\].*", "", base)
         .replace("[vehicle]", "[vehicle]\nstages = 3", 1), "stages"),
        ("payload as text", mutate(base, r"^payload_mass = .*$", 'payload_mass = "10"'),
         "payload_mass"),
        ("TOML syntax error", base.replace("[limits]", "[limits", 1), "line"),
        ("duplicate key", mutate(base, r"^dry_mass = (.*)$", "dry_mass = \\1\ndry_mass = 1.0"),
         "line"),
        ("empty file", "", "[vehicle]"),
        ("non-UTF-8 file", base.encode().replace(b"ascent", b"asc\xffent", 1), None),
        ("random bytes", os.urandom(4096), None),
        ("NUL bytes", b"\0" * 1000, None),
    ]
    for line in re.findall(r"(?m)^(\w+) = ([0-9][0-9.eE+-]*)\s*(?:#.*)?$", base):
        key = line[0]
        if len([x for x in m if x[2] == key]) == 0 and len(m) < 44:
            m.append((f"{key} NaN", mutate(base, rf"^{key} = .*$", f"{key} = nan"), key))
    return m


def invocations(tmp):
    """``[(label, argv after "ascent_opt", what the error must name or None), ...]``."""
    base = resolve_problem_path("ascent200").read_text()
    runs = []
    for label, content, names in problem_mutations(base):
        path = tmp / f"p{len(runs)}.toml"
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
        runs.append((f"problem: {label}", ["simulate", str(path)], names or path.name))
    folder = tmp / "folder.toml"
    folder.mkdir()
    good = tmp / "good.toml"
    good.write_text(base)
    winds = tmp / "winds"
    winds.mkdir()
    (winds / "neg.toml").write_text('[[case]]\nname = "x"\nspeed = -10.0\n')
    (winds / "key.toml").write_text('[[case]]\nname = "x"\nfoo = 1.0\n')
    (winds / "zero.toml").write_text('[[case]]\nkind = "table"\nname = "z"\nfile = "/dev/zero"\n')
    (winds / "pw.toml").write_text('[[case]]\nkind = "table"\nname = "p"\nfile = "/etc/passwd"\n')
    (winds / "dir.toml").write_text(f'[[case]]\nkind = "table"\nname = "d"\nfile = "{winds}"\n')
    (winds / "rows.toml").write_text('[[case]]\nkind = "table"\nname = "r"\n'
                                     'rows = [[0.0, 1.0], [1000.0, nan, 0.0]]\n')
    (winds / "profile.csv").write_bytes(b"altitude_m,east_m_s,north_m_s\n0,\xff,1\n")
    (winds / "latin1.toml").write_text('[[case]]\nkind = "table"\nname = "l"\n'
                                       'file = "profile.csv"\n')
    (winds / "wide.csv").write_text("altitude_m,east_m_s,north_m_s\n0,1," + "9" * 200_000 + "\n")
    (winds / "wide.toml").write_text('[[case]]\nkind = "table"\nname = "w"\nfile = "wide.csv"\n')
    fifo = tmp / "fifo.toml"
    os.mkfifo(fifo)
    loop = tmp / "loop.toml"
    loop.symlink_to(loop)
    values = ", ".join(repr(150.0 + k) for k in range(100))
    huge = tmp / "huge.toml"
    huge.write_text('problem = "ascent200"\ntask = "simulate"\n[vary]\n' + "".join(
        f'"{p}" = [{values}]\n' for p in ("guidance.pitchover_speed", "guidance.pitchover_angle",
                                          "vehicle.stages[0].dry_mass",
                                          "vehicle.stages[0].isp_vac")))
    study = tmp / "study.toml"
    study.write_text('problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                     '"guidance.pitchover_speed" = [150.0, 160.0]\n')
    studies = {
        "unknown key": 'problem = "ascent200"\ntask = "simulate"\nfoo = 1\n[vary]\n'
                       '"guidance.pitchover_speed" = [150.0]\n',
        "missing path": 'problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                        '"guidance.nothing" = [1.0]\n',
        "value text": 'problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                      '"guidance.pitchover_speed" = ["a"]\n',
        "empty vary": 'problem = "ascent200"\ntask = "simulate"\n[vary]\n',
        "task bogus": 'problem = "ascent200"\ntask = "fly"\n[vary]\n'
                      '"guidance.pitchover_speed" = [150.0]\n',
        "design bogus": 'problem = "ascent200"\ntask = "simulate"\ndesign = "cube"\n[vary]\n'
                        '"guidance.pitchover_speed" = [150.0]\n',
        "n negative": 'problem = "ascent200"\ntask = "simulate"\ndesign = "random"\n'
                      'n = -3\n[vary]\n"guidance.pitchover_speed" = {low = 1.0, high = 2.0}\n',
        "method bogus": 'problem = "ascent200"\nmethod = {kind = "euler"}\n[vary]\n'
                        '"limits.max_dynamic_pressure" = [3e4]\n',
        "problem missing": 'problem = "nowhere"\ntask = "simulate"\n[vary]\n'
                           '"guidance.pitchover_speed" = [150.0]\n',
        "stage index out": 'problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                           '"vehicle.stages[5].dry_mass" = [1.0]\n',
        "NaN value": 'problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                     '"guidance.pitchover_speed" = [nan]\n',
    }
    for label, text in studies.items():
        path = tmp / f"study_{label.replace(' ', '_')}.toml"
        path.write_text(text)
        runs.append((f"study: {label}", ["sweep", str(path)], path.name))
    nonutf = tmp / "nonutf.csv"
    nonutf.write_bytes(b"case,x\n0,\xff\xfe\n")
    foreign = tmp / "foreign.csv"
    foreign.write_text("a,b\n1,2\n")
    ragged = tmp / "ragged.csv"
    ragged.write_text("case,study\n0\n")
    store_dir = tmp / "storedir.csv"
    store_dir.mkdir()
    runs += [
        ("missing problem", ["simulate", str(tmp / "nope.toml")], "nope.toml"),
        ("directory as problem", ["simulate", str(folder)], "folder.toml"),
        ("/dev/zero as problem", ["simulate", "/dev/zero"], "/dev/zero"),
        ("/etc/passwd as problem", ["simulate", "/etc/passwd"], "/etc/passwd"),
        ("unknown bundled name", ["simulate", "no_such_problem"], "no_such_problem"),
        ("/etc/passwd as --winds", ["loads", "ascent200", "--simulate", "--winds",
                                    "/etc/passwd"], "/etc/passwd"),
        ("/dev/zero as --winds", ["loads", "ascent200", "--simulate", "--winds", "/dev/zero"],
         "/dev/zero"),
        ("directory as --winds", ["loads", "ascent200", "--simulate", "--winds", str(winds)],
         "winds"),
        ("missing --winds", ["loads", "ascent200", "--simulate", "--winds",
                             str(tmp / "w.toml")], "w.toml"),
        ("wind speed negative", ["loads", "ascent200", "--simulate", "--winds",
                                 str(winds / "neg.toml")], "speed"),
        ("wind unknown key", ["loads", "ascent200", "--simulate", "--winds",
                              str(winds / "key.toml")], "foo"),
        ("wind profile /dev/zero", ["loads", "ascent200", "--simulate", "--winds",
                                    str(winds / "zero.toml")], "/dev/zero"),
        ("wind profile /etc/passwd", ["loads", "ascent200", "--simulate", "--winds",
                                      str(winds / "pw.toml")], "passwd"),
        ("wind profile a directory", ["loads", "ascent200", "--simulate", "--winds",
                                      str(winds / "dir.toml")], "winds"),
        ("wind rows ragged, NaN", ["loads", "ascent200", "--simulate", "--winds",
                                   str(winds / "rows.toml")], "rows"),
        ("wind profile not UTF-8", ["loads", "ascent200", "--simulate", "--winds",
                                    str(winds / "latin1.toml")], "profile.csv"),
        ("wind profile field of 200 kB", ["loads", "ascent200", "--simulate", "--winds",
                                          str(winds / "wide.toml")], "wide.csv"),
        ("FIFO as problem", ["simulate", str(fifo)], "fifo.toml"),
        ("symlink loop as problem", ["simulate", str(loop)], "loop.toml"),
        ("grid of 10^8 cases", ["sweep", str(huge)], "grid"),
        ("--out under /proc", ["simulate", "ascent200", "--out", "/proc/x.json"], "x.json"),
        ("loads without airframe", ["loads", "vacuum_linear_tangent", "--simulate"],
         "airframe"),
        ("non-UTF-8 store", ["sweep", str(study), "--out", str(nonutf)], "nonutf.csv"),
        ("foreign CSV store", ["sweep", str(study), "--out", str(foreign)], "foreign.csv"),
        ("ragged CSV store", ["sweep", str(study), "--out", str(ragged)], "ragged.csv"),
        ("store a directory", ["sweep", str(study), "--out", str(store_dir)], "storedir.csv"),
        ("store in a missing folder", ["sweep", str(study), "--out",
                                       str(tmp / "no" / "s.csv")], "s.csv"),
        ("store .txt", ["sweep", str(study), "--out", str(tmp / "s.txt")], "s.txt"),
        ("--retry-failed without --out", ["sweep", str(study), "--retry-failed"],
         "--retry-failed"),
        ("--scheduler garbage", ["sweep", str(study), "--scheduler", "garbage"], "garbage"),
        ("--scheduler refused port", ["sweep", str(study), "--scheduler", "tcp://127.0.0.1:1",
                                      "--connect-timeout", "2"], "127.0.0.1:1"),
        ("--scheduler http://", ["sweep", str(study), "--scheduler", "http://example:80"],
         "http"),
        ("--connect-timeout alone", ["sweep", str(study), "--connect-timeout", "3"],
         "--connect-timeout"),
        ("--connect-timeout nan", ["sweep", str(study), "--scheduler", "tcp://127.0.0.1:1",
                                   "--connect-timeout", "nan"], "--connect-timeout"),
        ("--tls-cert alone", ["sweep", str(study), "--tls-cert", str(good)], "--tls-cert"),
        ("--workers 0", ["sweep", str(study), "--workers", "0"], "--workers"),
        ("--workers -3", ["sweep", str(study), "--workers", "-3"], "--workers"),
        ("--timeout nan", ["sweep", str(study), "--timeout", "nan"], "--timeout"),
        ("--timeout -1", ["sweep", str(study), "--timeout", "-1"], "--timeout"),
        ("--timeout inf", ["sweep", str(study), "--timeout", "inf"], "--timeout"),
        ("missing study", ["sweep", str(tmp / "nostudy.toml")], "nostudy.toml"),
        ("study a directory", ["sweep", str(folder)], "folder.toml"),
        ("/dev/zero as study", ["sweep", "/dev/zero"], "/dev/zero"),
        ("--nodes 0", ["solve", "ascent200", "--nodes", "0"], "--nodes"),
        ("--nodes -5", ["solve", "ascent200", "--nodes", "-5"], "--nodes"),
        ("--nodes 10^9", ["solve", "ascent200", "--nodes", "1000000000"], "intervals"),
        ("--nodes abc", ["solve", "ascent200", "--nodes", "abc"], "--nodes"),
        ("--method bogus", ["solve", "ascent200", "--method", "euler"], "--method"),
        ("--mesh-tolerance -1", ["solve", "ascent200", "--mesh-tolerance", "-1"],
         "--mesh-tolerance"),
        ("--mesh-tolerance nan", ["solve", "ascent200", "--mesh-tolerance", "nan"],
         "--mesh-tolerance"),
        ("--max-iter -1", ["solve", "ascent200", "--max-iter", "-1"], "--max-iter"),
        ("--log in a missing folder", ["solve", "ascent200", "--log",
                                       str(tmp / "no" / "log.txt")], "log.txt"),
        ("--out in a missing folder", ["simulate", "ascent200", "--out",
                                       str(tmp / "no" / "x.json")], "x.json"),
        ("--out .txt", ["simulate", "ascent200", "--out", str(tmp / "x.txt")], "x.txt"),
        ("--out a directory", ["simulate", "ascent200", "--out", str(store_dir)],
         "storedir.csv"),
        ("--plot .xyz", ["simulate", "ascent200", "--plot", str(tmp / "x.xyz")], "x.xyz"),
        ("--pitchover nan 5", ["compare", "ascent200", "--pitchover", "nan", "5"],
         "pitchover_speed"),
        ("--pitchover 150 -90", ["compare", "ascent200", "--pitchover", "150", "-90"],
         "pitchover_angle"),
        ("loads --simulate --nodes", ["loads", "ascent200", "--simulate", "--nodes", "20"],
         "--nodes"),
        ("loads --out .csv", ["loads", "ascent200", "--simulate", "--out",
                              str(tmp / "l.csv")], "l.csv"),
        ("unknown subcommand", ["fly", "ascent200"], "fly"),
        ("unknown flag", ["simulate", "ascent200", "--fast"], "--fast"),
        ("validate /dev/zero", ["validate", "/dev/zero"], "/dev/zero"),
    ]
    return runs


def classify(rc, err, names):
    """``clear``, ``usage``, ``traceback`` or ``other``."""
    if "Traceback" in err:
        return "traceback"
    lines = err.strip("\n").splitlines()
    if rc == 2 and len(lines) >= 2 and lines[0].startswith("usage:") and "error:" in lines[-1]:
        return "usage"
    if rc == 2 and len(lines) == 1 and err.endswith("\n") and (
            names is None or names.lower() in lines[0].lower()):
        return "clear"
    return "other"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-v", "--verbose", action="store_true", help="print every run's stderr")
    args = ap.parse_args()
    t0 = time.perf_counter()
    counts = {"clear": 0, "usage": 0, "traceback": 0, "other": 0}
    listed = []
    with tempfile.TemporaryDirectory(prefix="audit_cli_") as d:
        tmp = Path(d)
        runs = invocations(tmp)
        for label, argv, names in runs:
            try:
                r = subprocess.run([sys.executable, "-m", "ascent_opt", *argv],
                                   capture_output=True, text=True, errors="replace",
                                   timeout=TIMEOUT, cwd=tmp, preexec_fn=limit_memory)
                rc, err = r.returncode, r.stderr
            except subprocess.TimeoutExpired:
                rc, err = None, f"(no end within {TIMEOUT:g} s)"
            kind = "other" if rc is None else classify(rc, err, names)
            counts[kind] += 1
            last = err.strip().splitlines()[-1] if err.strip() else ""
            if kind in ("traceback", "other"):
                listed.append((kind, label, rc, err if kind == "traceback" else err.strip()))
            if args.verbose or kind in ("traceback", "other"):
                print(f"[{kind}] {label}: rc {rc}: {last[:200]}", flush=True)
    print(f"\n{len(runs)} bad invocations: " + ", ".join(f"{k} {v}" for k, v in counts.items())
          + f" ({time.perf_counter() - t0:.0f} s)")
    for kind, label, rc, err in listed:
        print(f"\n--- {kind}: {label} (exit {rc})\n{err[-3000:]}")


if __name__ == "__main__":
    main()
