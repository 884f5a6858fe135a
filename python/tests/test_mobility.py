"""trackride.mobility against the CLI: the default study of vehicles/m113.json
row for row and bit for bit (through the README's example, which compares
two vehicles), a fleet with a measured course on threads and on a two-worker
Dask cluster, and bad input refused before any course runs."""

import glob
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import trackride
from conftest import CLI, SOURCE

M113 = os.path.abspath(os.path.join(SOURCE, "vehicles", "m113.json"))
PAPER = os.path.abspath(os.path.join(SOURCE, "vehicles", "paper.json"))


def cli_rows(out_dir):
    """{course stem: the row the CLI kept in rows/*.json}."""
    rows = {}
    for path in glob.glob(os.path.join(out_dir, "rows", "*.json")):
        with open(path) as f:
            rows[os.path.basename(path)[:-5]] = json.load(f)
    return rows


def cli_table_fields(out_dir):
    """{course stem: (speed, metric, runs) fields of the CLI's tables}."""
    fields = {}
    for table, prefix in (("ride_limited_speed.csv", "roughness_"), ("obstacle_speed.csv", "obstacle_"),
                          ("measured_course_speed.csv", None)):
        path = os.path.join(out_dir, table)
        if not os.path.exists(path):
            continue
        for line in open(path).read().splitlines()[1:]:
            f = line.split(",")
            if prefix is None:  # course,rating_in,profile_rms_in,speed,...
                fields["course_" + f[0]] = tuple(f[3:6])
            else:
                fields[prefix + f[0].replace(".", "p") + "in"] = tuple(f[1:4])
    return fields


def records(rows):
    """The rows of a DataFrame or a structured array, each indexable by column."""
    return [r for _, r in rows.iterrows()] if hasattr(rows, "iterrows") else list(rows)


def assert_rows_are_the_cli(result, vehicle, out_dir):
    mine = [r for r in records(result.rows) if r["vehicle"] == vehicle]
    kept, fields = cli_rows(out_dir), cli_table_fields(out_dir)
    assert sorted(r["course"] for r in mine) == sorted(kept)
    for r in mine:
        k = kept[r["course"]]
        assert (bool(r["ok"]), bool(r["limited"]), bool(r["at_lowest"]), int(r["runs"])) == \
            (k["ok"], k["limited"], k["at_lowest"], k["runs"]), r["course"]
        assert r["level_in"] == k["level"]
        if k["ok"]:
            assert r["speed_kmh"] == k["speed_kmh"] and r["metric"] == k["metric"], r["course"]  # bit for bit
            assert r["scenario"] == json.loads(k["scenario"])
            assert (result.speed_text(r), "%.6g" % r["metric"], str(r["runs"])) == fields[r["course"]]
        else:
            assert r["error"] == k["error"] and np.isnan(r["speed_kmh"]) and r["scenario"] is None


@pytest.fixture(scope="module")
def cli_default_m113(tmp_path_factory):
    d = tmp_path_factory.mktemp("m113")
    p = subprocess.run([CLI, "mobility", M113, "--out", d], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return d


def readme_example():
    """The README's Python mobility example (the block after its marker)."""
    text = open(os.path.join(SOURCE, "README.md")).read()
    block = re.search(r"<!-- python-mobility-example -->\s*```python\n(.*?)```", text, re.S)
    assert block, "README.md has no python-mobility-example block"
    return block.group(1)


def test_the_readme_example_runs_and_its_m113_is_the_cli_default_study(cli_default_m113, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    code = readme_example()
    assert len(code.strip().splitlines()) <= 12
    monkeypatch.chdir(SOURCE)  # its paths are the repository's
    monkeypatch.setenv("MPLBACKEND", "Agg")
    figure = str(tmp_path / "fleet.png")
    scope = {}
    exec(compile(code.replace('"mobility_fleet.png"', repr(figure)), "README.md", "exec"), scope)
    m = scope["m"]
    assert m.vehicles == ["m113", "m113_fielded"]
    assert os.path.getsize(figure) > 10000
    assert len(m.rows) == 24 and not m.failures
    assert_rows_are_the_cli(m, "m113", cli_default_m113)


QUICK = dict(roughness_in=[0.5, 1], obstacles_in=[8], window_m=50, top_speed_kmh=10)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """A measured lane, the CLI's fleet directory over it and the quick courses."""
    d = tmp_path_factory.mktemp("fleet")
    lane = d / "lane_b.csv"
    scen = d / "lane.json"
    scen.write_text(json.dumps({"vehicle": PAPER, "road": {"type": "rms_course", "rms_in": 1.2, "seed": 2,
                                                            "length_m": 100, "spectrum": "krc"},
                                "speed_kmh": 10, "duration_s": 1}))
    assert subprocess.run([CLI, "road", scen, "--out", lane, "--step-m", "0.0762", "--from-m", "0", "--to-m", "100"],
                          capture_output=True).returncode == 0
    p = subprocess.run([CLI, "mobility", M113, PAPER, "--roughness-in", "0.5,1", "--obstacles-in", "8", "--window-m",
                        "50", "--top-speed-kmh", "10", "--course", f"{lane}:1.2", "--out", d / "out"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return str(lane), d / "out"


def test_a_fleet_on_threads_is_the_cli_fleet(fleet):
    lane, out = fleet
    m = trackride.mobility([M113, PAPER], courses=[f"{lane}:1.2"], progress=False, **QUICK)
    assert m.vehicles == ["m113", "paper"] and len(m.rows) == 8
    for v in m.vehicles:
        assert_rows_are_the_cli(m, v, out / v)
    assert list(m.measured["course"]) == ["course_lane_b"] * 2
    assert all(m.measured["profile_rms_in"] > 0) and all(np.isnan(m.ride["profile_rms_in"]))
    # The long table's fields, from the Python rows.
    long = open(out / "mobility.csv").read().splitlines()[1:]
    assert [",".join([r["vehicle"], r["table"], r["course"], "%g" % r["level_in"], m.speed_text(r),
                      "%.6g" % r["metric"], r["unit"], str(r["runs"])]) for r in records(m.rows)] == \
        [",".join(line.split(",")[:8]) for line in long]


def test_rows_as_a_structured_array_or_a_dataframe(fleet):
    lane, out = fleet
    a = trackride.mobility(PAPER, obstacles_in=[8], roughness_in=[], top_speed_kmh=10, progress=False, as_frame=False)
    assert isinstance(a.rows, np.ndarray) and a.rows.dtype.names[:4] == ("vehicle", "table", "course", "level_in")
    assert a.vehicles == ["paper"] and list(a.obstacle["course"]) == ["obstacle_8in"]
    pandas = pytest.importorskip("pandas")
    b = trackride.mobility({**json.load(open(PAPER))}, names=["table1"], obstacles_in=[8], roughness_in=[],
                           top_speed_kmh=10, progress=False, as_frame=True)
    assert isinstance(b.rows, pandas.DataFrame) and list(b.rows["vehicle"]) == ["table1"]
    assert b.rows["speed_kmh"][0] == a.rows["speed_kmh"][0] and b.rows["metric"][0] == a.rows["metric"][0]


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, protocol="tcp",
                                       host="127.0.0.1", dashboard_address=None, silence_logs=40)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_a_fleet_on_a_two_worker_cluster_is_the_same_bit_for_bit(fleet, client):
    lane, out = fleet
    m = trackride.mobility([M113, PAPER], courses=[(lane, 1.2)], client=client, progress=False, **QUICK)
    for v in m.vehicles:
        assert_rows_are_the_cli(m, v, out / v)


def directory_files(d):
    """{relative path: bytes} of every file in d but the lock."""
    out = {}
    for root, _, files in os.walk(d):
        for f in files:
            if f != ".trackride.lock":
                path = os.path.join(root, f)
                out[os.path.relpath(path, d)] = open(path, "rb").read()
    return out


def test_python_m_trackride_mobility_writes_the_cli_directory(fleet, client, tmp_path):
    lane, out = fleet
    args = [M113, PAPER, "--roughness-in", "0.5,1", "--obstacles-in", "8", "--window-m", "50", "--top-speed-kmh",
            "10", "--course", f"{lane}:1.2", "--scheduler", client.scheduler.address]

    def python_m(*more):
        return subprocess.run([sys.executable, "-m", "trackride", "mobility", *map(str, args), *map(str, more)],
                              capture_output=True, text=True)

    p = python_m("--out", tmp_path / "d")
    assert p.returncode == 0, p.stderr
    assert "mobility: 8 courses (8 run now, 0 failed)" in p.stdout
    assert directory_files(tmp_path / "d") == directory_files(out)
    # --resume per vehicle and course, as the CLI's.
    os.remove(tmp_path / "d" / "paper" / "rows" / "roughness_1in.json")
    p = python_m("--out", tmp_path / "d", "--resume")
    assert "8 courses (7 done before)" in p.stderr and "(1 run now" in p.stdout, p.stderr
    assert directory_files(tmp_path / "d") == directory_files(out)
    # Shards on the cluster, joined by the CLI's merge.
    for k in (1, 2):
        p = python_m("--out", tmp_path / f"s{k}", "--shard", f"{k}/2")
        assert p.returncode == 0 and "join the shards with trackride mobility-merge" in p.stdout, p.stderr
    p = subprocess.run([CLI, "mobility-merge", tmp_path / "s1", tmp_path / "s2", "--out", tmp_path / "merged"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert directory_files(tmp_path / "merged") == directory_files(out)
    # Bad input: the CLI's one line, exit 2, before the scheduler is asked.
    p = subprocess.run([sys.executable, "-m", "trackride", "mobility", M113, "--obstacles-in", "6,6", "--scheduler",
                        "tcp://127.0.0.1:1", "--out", tmp_path / "bad"], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr == "trackride: command line: --obstacles-in: lists 6 in twice\n"
    assert not os.path.exists(tmp_path / "bad")


@pytest.mark.parametrize("kwargs, message", [
    (dict(vehicles=[M113, "/no/such/vehicle.json"]), "/no/such/vehicle.json: cannot open"),
    (dict(vehicles=M113, obstacles_in=[6, 40]), "command line: --obstacles-in: values must be in (0, 39] in"),
    (dict(vehicles=M113, roughness_in=[1, 1]), "command line: --roughness-in: lists 1 in twice"),
    (dict(vehicles=M113, courses=["/no/such/lane.csv:1.5"]), "/no/such/lane.csv"),
    (dict(vehicles=M113, courses=["lane.csv"]), "arguments: courses: expects FILE:RATING_IN"),
    (dict(vehicles=M113, point="gunner"), 'm113.json: ride_points: has no point named "gunner"'),
    (dict(vehicles={"name": "x"}), "<vehicle dict>: "),
    (dict(vehicles=[M113, M113]), "command line: vehicle: two vehicles named m113"),
    (dict(vehicles=[PAPER], names=["a", "b"]), "arguments: names: 2 names for 1 vehicles"),
])
def test_bad_input_is_refused_before_any_course_runs(kwargs, message, capfd):
    with pytest.raises(trackride.InputError) as e:
        trackride.mobility(**kwargs)
    assert message in str(e.value)
    assert "\n" not in str(e.value)
    assert capfd.readouterr().err == ""  # not one course's line
