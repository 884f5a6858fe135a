"""Sweeps on a real Dask cluster (a scheduler and two worker processes on
this machine, talking TCP): the rows equal the CLI's, python3 -m trackride
sweep writes the CLI's sweep.csv with its --resume rules, and a worker
killed mid-sweep loses and duplicates no row."""

import os
import signal
import subprocess
import sys

import pytest

distributed = pytest.importorskip("distributed")

import trackride
from trackride import _cluster, _trackride
from conftest import table_rows, without_wall, write_sweep_scenario


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, protocol="tcp",
                                       host="127.0.0.1", dashboard_address=None, silence_logs=40)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def cli_sweep(tmp_path_factory):
    """A sweep scenario and the CLI's table of it."""
    from conftest import CLI

    d = tmp_path_factory.mktemp("cli")
    scenario = write_sweep_scenario(d / "s.json")
    assert subprocess.run([CLI, "sweep", scenario, "--out", d / "out", "--jobs", "2"],
                          capture_output=True).returncode == 1  # its "fast" cases fail
    return scenario, d / "out"


def test_a_dask_sweep_is_the_cli_table(client, cli_sweep):
    scenario, out = cli_sweep
    rows = trackride.sweep(scenario, client=client)
    assert [without_wall(r) for r in rows] == table_rows(out / "sweep.csv")


def python_m(*args):
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "trackride", *map(str, args)], capture_output=True, text=True, env=env)


def test_python_m_trackride_sweep_writes_the_cli_files(client, cli_sweep, tmp_path):
    scenario, out = cli_sweep
    address = client.scheduler.address
    p = python_m("sweep", scenario, "--scheduler", address, "--out", tmp_path / "d")
    assert p.returncode == 1, p.stderr  # failed rows, as the CLI says
    assert "9 cases (9 run now, 3 failed)" in p.stdout
    assert table_rows(tmp_path / "d" / "sweep.csv") == table_rows(out / "sweep.csv")
    with open(tmp_path / "d" / "sweep.manifest.json") as a, open(out / "sweep.manifest.json") as b:
        assert a.read() == b.read()
    assert not (tmp_path / "d" / "sweep.partial.csv").exists()
    # --resume: nothing left to run; a sweep of another scenario is refused as the CLI refuses it.
    p = python_m("sweep", scenario, "--scheduler", address, "--out", tmp_path / "d", "--resume")
    assert "9 cases (0 run now" in p.stdout, p.stderr
    p = python_m("sweep", scenario, "--scheduler", address, "--out", tmp_path / "d", "--resume",
                 "--set", "duration_s=0.25")
    assert p.returncode == 2
    assert "made by a different sweep: the scenario differs at /duration_s" in p.stderr
    assert p.stderr.count("\n") == 1
    # An interrupted table resumes with the CLI's rules: only the missing rows run.
    lines = open(tmp_path / "d" / "sweep.csv").read().splitlines(keepends=True)
    with open(tmp_path / "d" / "sweep.partial.csv", "w") as f:
        f.writelines(lines[:5])
    os.remove(tmp_path / "d" / "sweep.csv")
    p = python_m("sweep", scenario, "--scheduler", address, "--out", tmp_path / "d", "--resume")
    assert "9 cases (5 run now" in p.stdout, p.stderr
    assert table_rows(tmp_path / "d" / "sweep.csv") == table_rows(out / "sweep.csv")


def test_no_scheduler_is_one_line_and_exit_2(cli_sweep, tmp_path):
    scenario, _ = cli_sweep
    p = python_m("sweep", scenario, "--scheduler", "tcp://127.0.0.1:9", "--out", tmp_path / "x",
                 "--connect-timeout-s", "1")
    assert p.returncode == 2
    assert p.stderr.startswith("trackride: ") and p.stderr.strip().count("\n") == 0, p.stderr


def test_a_worker_killed_mid_sweep_loses_and_duplicates_no_row(client, tmp_path):
    scenario = write_sweep_scenario(tmp_path / "s.json", speeds=(20, 30, 40, 50), frequencies=(0.1, 0.2, 0.3, 0.4),
                                    duration_s=6)
    header, text, cases = _trackride.plan(os.path.abspath(scenario), True, os.path.abspath(scenario),
                                          os.path.dirname(os.path.abspath(scenario)), [])
    pids = client.run(os.getpid)
    lines, killed = {}, []

    def on_line(index, line):
        assert index not in lines, f"case {index} twice"
        lines[index] = line
        if not killed:  # kill a worker that is running a case right now
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:  # 16 cases of 6 s simulated: work is left queued after the first row
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(busy[0])

    path = os.path.abspath(scenario)
    _cluster.gather(client, text, path, os.path.dirname(path), [], cases, on_line, progress=False)
    assert killed
    assert sorted(lines) == list(range(16))  # every case, once
    fields = _trackride.sweep_table_fields(header)
    alone = trackride.sweep(scenario, jobs=2)
    assert [without_wall(trackride.sweep_row(fields, lines[i])) for i in range(16)] == \
        [without_wall(r) for r in alone]
    client.wait_for_workers(2, timeout=60)  # the nanny restarts it, for the tests after this one


def test_a_worker_that_would_compute_something_else_refuses(cli_sweep):
    scenario, _ = cli_sweep
    path = os.path.abspath(scenario)
    header, text, cases = _trackride.plan(path, True, path, os.path.dirname(path), [])
    index, values, overrides, fingerprint = cases[0]
    assert "status" in header and len(cases) == 9
    row = _trackride.sweep_case_row(text, path, os.path.dirname(path), [], index, values, overrides, fingerprint)
    assert row.startswith("0,20,0.1,ok,")
    with pytest.raises(RuntimeError, match="computes something else here than where the sweep was planned"):
        _trackride.sweep_case_row(text, path, os.path.dirname(path), [], index, values, overrides, "0" * 16)
