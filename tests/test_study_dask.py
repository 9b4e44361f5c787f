"""Studies on a real dask.distributed LocalCluster (localhost, started here): the same
table as the local process pool, and faults (a hanging case, a worker killed mid-case)
recorded as failed while every other case completes."""

import os
import time

import pytest

from ascent_opt import HermiteSimpson, load_problem
from ascent_opt.study import TIMING_COLUMNS, study

distributed = pytest.importorskip("distributed")

VARY = {"limits.max_dynamic_pressure": [30e3, 40e3, 50e3]}
MESH = HermiteSimpson(40)


def hang_at_40_kpa(problem):
    if problem.limits.max_dynamic_pressure == 40e3:
        time.sleep(120)
    return {"q_max": problem.limits.max_dynamic_pressure}


def crash_at_40_kpa(problem):
    if problem.limits.max_dynamic_pressure == 40e3:
        os._exit(3)
    return {"q_max": problem.limits.max_dynamic_pressure}


@pytest.fixture(scope="module")
def client():
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.logging.distributed": "error"}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        with distributed.Client(cluster) as c:
            yield c
        cluster.close()


def strip(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_dask_gives_the_table_of_the_local_pool(client):
    problem = load_problem("ascent200")
    on_dask = study(problem, VARY, method=MESH, scheduler=client, sensitivities=True)
    local = study(problem, VARY, method=MESH, workers=2, sensitivities=True)
    assert on_dask.summary()["succeeded"] == 3
    assert strip(on_dask.rows) == strip(local.rows)  # bit for bit, sensitivities included
    rates = [r["d_objective/d_limits.max_dynamic_pressure"] for r in on_dask.rows]
    assert rates[0] > rates[1] > rates[2] > 0  # m/s per Pa: worth less as q_max rises


def test_a_hanging_case_times_out_and_the_others_complete(client):
    result = study(load_problem("ascent200"), VARY, task=hang_at_40_kpa, scheduler=client,
                   timeout=3.0)
    assert [r["error"] for r in result.rows] == ["", "timed out after 3 s", ""]
    assert [r.get("q_max") for r in result.rows] == [30e3, None, 50e3]


def test_a_worker_killed_mid_case_fails_that_case_only(client):
    result = study(load_problem("ascent200"), VARY, task=crash_at_40_kpa, scheduler=client)
    errors = [r["error"] for r in result.rows]
    assert errors[0] == errors[2] == "" and errors[1].startswith("KilledWorker")
    assert [r.get("q_max") for r in result.rows] == [30e3, None, 50e3]


# ---------------------------------------------------------------- connection and TLS

SIM_STUDY = ('problem = "ascent200"\ntask = "simulate"\n[vary]\n'
             '"guidance.pitchover_speed" = [140.0, 150.0]\n')


def one_line_error(capsys, argv):
    """``(status, stderr, seconds)`` of ``ascent-opt`` run with ``argv``."""
    from ascent_opt.cli import main

    t0 = time.monotonic()
    status = main(argv)
    seconds = time.monotonic() - t0
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return status, err, seconds


def test_an_unreachable_scheduler_is_a_clear_error_within_the_timeout(tmp_path, capsys):
    """Nothing listens on port 1: the study stops after connect_timeout (default 5 s)
    with one ProblemError naming the address, not Dask's 30 s and a traceback."""
    from ascent_opt import ProblemError

    t0 = time.monotonic()
    with pytest.raises(ProblemError, match=r"scheduler = 'tcp://127.0.0.1:1': cannot "
                                           r"connect .*connect_timeout = 1 s"):
        study(load_problem("ascent200"), VARY, task=hang_at_40_kpa,
              scheduler="tcp://127.0.0.1:1", connect_timeout=1)
    assert time.monotonic() - t0 < 5
    study_file = tmp_path / "s.toml"
    study_file.write_text(SIM_STUDY)
    status, err, seconds = one_line_error(capsys, ["sweep", str(study_file), "--scheduler",
                                                   "tcp://127.0.0.1:1"])
    assert status == 2 and "'tcp://127.0.0.1:1': cannot connect" in err and seconds < 10


@pytest.mark.parametrize("address, words", [
    ("garbage", "missing port number"), ("tcp://host:port", "invalid literal"),
    ("foo://host:1", "unknown address scheme 'foo'"),
    ("tls://127.0.0.1:1", "a tls:// address needs TLS certificates")])
def test_a_bad_scheduler_address_is_one_line(tmp_path, capsys, address, words):
    study_file = tmp_path / "s.toml"
    study_file.write_text(SIM_STUDY)
    status, err, seconds = one_line_error(capsys, ["sweep", str(study_file), "--scheduler",
                                                   address])
    assert status == 2 and f"scheduler = {address!r}: " in err and words in err
    assert seconds < 5


def test_bad_security_arguments_are_refused(tmp_path, capsys):
    from ascent_opt import ProblemError

    problem = load_problem("ascent200")
    for kwargs, words in [({"security": "tls.yaml", "scheduler": "tls://h:1"},
                           "give a distributed.Security"),
                          ({"security": distributed.Security()}, "without a scheduler"),
                          ({"connect_timeout": 0, "scheduler": "tcp://h:1"}, "positive"),
                          ({"security": distributed.Security(require_encryption=True),
                            "scheduler": "tcp://h:1"}, "requires encryption")]:
        with pytest.raises(ProblemError, match=words):
            study(problem, VARY, task=hang_at_40_kpa, **kwargs)
    study_file = tmp_path / "s.toml"
    study_file.write_text(SIM_STUDY)
    for flags, words in [(["--tls-cert", "c.pem"], "--tls-cert needs --scheduler"),
                         (["--scheduler", "tls://h:1", "--tls-cert", "c.pem"],
                          "needs --tls-ca-file too"),
                         (["--scheduler", "tls://h:1", "--tls-ca-file", "ca.pem",
                           "--tls-cert", "c.pem"], "--tls-ca-file ca.pem: no such file"),
                         (["--scheduler", "tls://h:1", "--tls-ca-file", str(study_file),
                           "--tls-cert", str(study_file)], "cannot be loaded"),
                         (["--scheduler", "tcp://h:1", "--connect-timeout", "0"],
                          "--connect-timeout 0"),
                         (["--connect-timeout", "2"], "--connect-timeout needs --scheduler")]:
        status, err, _ = one_line_error(capsys, ["sweep", str(study_file), *flags])
        assert status == 2 and words in err


def _openssl(*args):
    import subprocess

    subprocess.run(["openssl", *args], check=True, capture_output=True, timeout=60)


@pytest.fixture(scope="module")
def tls_files(tmp_path_factory):
    """A CA and one certificate it signed (for scheduler, worker and client), by openssl."""
    import shutil

    if shutil.which("openssl") is None:
        pytest.skip("openssl is needed to make test certificates")
    d = tmp_path_factory.mktemp("tls")
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(d / "ca.key"),
             "-out", str(d / "ca.pem"), "-days", "2", "-subj", "/CN=ascent-opt-test-ca")
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", str(d / "key.pem"),
             "-out", str(d / "req.csr"), "-subj", "/CN=localhost")
    _openssl("x509", "-req", "-in", str(d / "req.csr"), "-CA", str(d / "ca.pem"),
             "-CAkey", str(d / "ca.key"), "-CAcreateserial", "-out", str(d / "cert.pem"),
             "-days", "2")
    return d


def test_a_tls_cluster_gives_the_table_of_a_local_run(tls_files, tmp_path, capsys):
    """A LocalCluster that speaks only TLS: the study given a distributed.Security (and
    ascent-opt sweep given --tls-ca-file, --tls-cert, --tls-key) runs on it and gets the
    table of a run in this process; without the certificates it is refused."""
    from ascent_opt import ProblemError
    from ascent_opt.cli import main

    ca, cert, key = (str(tls_files / n) for n in ("ca.pem", "cert.pem", "key.pem"))
    both = {"tls_ca_file": ca, "require_encryption": True}
    cluster_security = distributed.Security(
        **both, tls_scheduler_cert=cert, tls_scheduler_key=key, tls_worker_cert=cert,
        tls_worker_key=key, tls_client_cert=cert, tls_client_key=key)
    client_security = distributed.Security(**both, tls_client_cert=cert, tls_client_key=key)
    problem = load_problem("ascent200")
    vary = {"guidance.pitchover_speed": [140.0, 150.0]}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tls://", security=cluster_security,
                                  dashboard_address=":0") as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://")
        on_tls = study(problem, vary, task="simulate", scheduler=address,
                       security=client_security)
        with pytest.raises(ProblemError, match="needs TLS certificates"):
            study(problem, vary, task="simulate", scheduler=address)
        study_file = tmp_path / "s.toml"
        study_file.write_text(SIM_STUDY)
        status = main(["sweep", str(study_file), "--json", "--scheduler", address,
                       "--tls-ca-file", ca, "--tls-cert", cert, "--tls-key", key])
        out = capsys.readouterr().out
    local = study(problem, vary, task="simulate")
    assert on_tls.summary()["succeeded"] == 2
    assert strip(on_tls.rows) == strip(local.rows)
    import json

    assert status == 0 and strip(json.loads(out)["rows"]) == strip(local.rows)


def test_a_server_that_is_no_scheduler_is_one_line(tmp_path, capsys):
    """An HTTP server at the address (a dashboard's port): one line saying it is no
    scheduler, at once, and no traceback of a half-started Client."""
    import socket
    import threading

    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]

    def answer():
        for _ in range(2):  # the probe, and nothing else should come
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            with conn:
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\ncontent-length: 0\r\n\r\n")

    threading.Thread(target=answer, daemon=True).start()
    study_file = tmp_path / "s.toml"
    study_file.write_text(SIM_STUDY)
    try:
        status, err, seconds = one_line_error(
            capsys, ["sweep", str(study_file), "--scheduler", f"tcp://127.0.0.1:{port}"])
    finally:
        listener.close()
    assert status == 2 and "the server there is not a Dask scheduler" in err and seconds < 5
    import gc

    gc.collect()
    assert capsys.readouterr().err == ""
