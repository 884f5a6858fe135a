"""The Python module against the CLI: the same numbers, bit for bit before
the CSV's rounding; the same errors; the GIL released while it simulates."""

import csv
import json
import os
import inspect
import signal
import sys
import threading
import time

import numpy as np
import pytest

import trackride
from conftest import FIG4, SOURCE, table_rows, without_wall, write_sweep_scenario


def csv_text(value):
    return "%.10g" % value


def assert_same_as_cli(result, out_dir):
    with open(os.path.join(out_dir, "timeseries.csv")) as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(result.timeseries)
    assert len(rows) - 1 == len(result.timeseries["t_s"])
    columns = list(result.timeseries.values())
    for r, row in enumerate(rows[1:]):
        assert row == [csv_text(c[r]) for c in columns], f"row {r}"
    with open(os.path.join(out_dir, "summary.json")) as f:
        summary = json.load(f)
    timing_cli, timing_py = summary.pop("timing"), dict(result.summary)
    assert set(timing_py.pop("timing")) == set(timing_cli)  # measured, so only the keys agree
    assert timing_py == summary


@pytest.mark.parametrize("overrides", [None, {"speed_kmh": 45, "road.amplitude_m": 0.05},
                                       {"model": "full", "duration_s": 1.0, "amplitude_after_s": 0.5}])
def test_run_equals_the_cli(cli, tmp_path, overrides):
    sets = [f"--set={k}={json.dumps(v)}" for k, v in (overrides or {}).items()]
    assert cli("run", FIG4, *sets, "--out", tmp_path).returncode == 0
    result = trackride.run(FIG4, overrides)
    assert result.complete and result.summary["complete"]
    assert all(a.dtype == np.float64 and a.flags.c_contiguous for a in result.timeseries.values())
    assert "driver_az_mps2" in result.timeseries  # the paper vehicle's ride point
    assert_same_as_cli(result, tmp_path)


def test_a_dict_scenario_is_its_file(tmp_path):
    with open(FIG4) as f:
        scenario = json.load(f)
    scenario["vehicle"] = os.path.join(os.path.dirname(FIG4), scenario["vehicle"])
    from_dict, from_file = trackride.run(scenario), trackride.run(FIG4)
    assert from_dict.timeseries.keys() == from_file.timeseries.keys()
    for name, values in from_file.timeseries.items():
        assert np.array_equal(from_dict.timeseries[name], values), name
    assert from_dict.summary["scenario"] == "<scenario dict>"


def cli_error(cli, *args):
    p = cli(*args)
    assert p.returncode == 2
    assert p.stderr.startswith("trackride: ") and p.stderr.count("\n") == 1
    return p.stderr[len("trackride: "):].strip()


def test_input_errors_say_what_the_cli_says(cli, tmp_path):
    with pytest.raises(trackride.InputError) as e:
        trackride.run(FIG4, {"speed_kmh": "fast"})
    assert isinstance(e.value, ValueError)
    assert str(e.value) == cli_error(cli, "run", FIG4, "--set", 'speed_kmh="fast"', "--out", tmp_path / "a")
    with pytest.raises(trackride.InputError) as e:
        trackride.run(str(tmp_path / "missing.json"))
    assert str(e.value) == cli_error(cli, "run", tmp_path / "missing.json", "--out", tmp_path / "b")
    with pytest.raises(trackride.InputError, match=r"<scenario dict>: .*vehicle"):
        trackride.run({"road": {"type": "flat"}, "speed_kmh": 10, "duration_s": 1})
    with pytest.raises(ValueError, match="to_m: must exceed from_m"):
        trackride.road(FIG4, from_m=5, to_m=1)
    with pytest.raises(TypeError):
        trackride.run(42)


def test_a_run_that_stops_early_keeps_its_samples(cli, tmp_path):
    overrides = {"solver.max_steps": 400}
    p = cli("run", FIG4, "--set", "solver.max_steps=400", "--out", tmp_path)
    assert p.returncode == 3
    with pytest.raises(trackride.SolverError) as e:
        trackride.run(FIG4, overrides)
    assert isinstance(e.value, RuntimeError)
    assert p.stderr.startswith(f"trackride: {e.value};")  # the CLI's message, then where its files are
    partial = e.value.result
    assert not partial.complete and partial.summary["complete"] is False
    assert 0 < partial.failure_t_s < 4 and len(partial.timeseries["t_s"]) > 10
    kept = trackride.run(FIG4, overrides, allow_incomplete=True)
    assert not kept.complete
    assert_same_as_cli(kept, tmp_path)
    assert all(np.isfinite(a).all() for a in kept.timeseries.values())


def test_road_and_trajectory_are_the_cli_listings(cli, tmp_path):
    assert cli("road", FIG4, "--from-m", 0, "--to-m", 20, "--step-m", 0.05, "--out", tmp_path / "r.csv").returncode == 0
    road = trackride.road(FIG4, from_m=0, to_m=20, step_m=0.05)
    with open(tmp_path / "r.csv") as f:
        lines = f.read().splitlines()[1:]
    assert lines == ["%.17g,%.12g" % xy for xy in zip(road["x_m"], road["y_m"])]
    assert cli("trajectory", FIG4, "--from-m", 0, "--to-m", 3, "--out", tmp_path / "t.csv").returncode == 0
    t = trackride.trajectory(FIG4, from_m=0, to_m=3)
    with open(tmp_path / "t.csv") as f:
        lines = [line for line in f.read().splitlines() if not line.startswith("#")][1:]
    assert lines == ["%.17g,%.17g,%.17g,%.17g,%.17g" % v for v in zip(t["x_m"], t["y_m"], t["normal_angle_rad"],
                                                                     t["slope"], t["curvature_per_m"])]
    assert t["wheel_radius_m"] > 0 and t["fit"] == "quintic"


def test_ride_metrics_on_arrays_are_the_cli_metrics(cli, tmp_path):
    t = np.arange(0, 8, 1e-3)
    az = np.sqrt(2) * np.sin(2 * np.pi * 5 * t) + 0.3 * np.sin(2 * np.pi * 1.3 * t)
    ax = 0.5 * np.sin(2 * np.pi * 2 * t)
    with open(tmp_path / "s.csv", "w") as f:
        f.write("t_s,az_mps2,ax_mps2\n" + "".join("%.17g,%.17g,%.17g\n" % v for v in zip(t, az, ax)))
    assert cli("ride-metrics", tmp_path / "s.csv", "--out", tmp_path / "m.json").returncode == 0
    with open(tmp_path / "m.json") as f:
        assert trackride.ride_metrics(t, az, ax) == json.load(f)
    # 1 m/s^2 RMS at 5 Hz: Pradko and Lee's 2.11 W (docs/RIDE.md).
    assert trackride.ride_metrics(t, np.sqrt(2) * np.sin(2 * np.pi * 5 * t))["vertical"]["absorbed_power_W"] == \
        pytest.approx(2.11, abs=0.03)
    with pytest.raises(trackride.InputError, match=r"t_s\[2\]: t_s is not uniformly sampled"):
        trackride.ride_metrics([0, 0.001, 0.0025, 0.0035], [0, 0, 0, 0])
    with pytest.raises(trackride.InputError, match="az_mps2: must have as many samples"):
        trackride.ride_metrics(t, az[:-1])


def test_sweep_rows_are_the_cli_table(cli, tmp_path):
    scenario = write_sweep_scenario(tmp_path / "s.json")
    assert cli("sweep", scenario, "--out", tmp_path / "cli", "--jobs", 2).returncode == 1  # "fast" fails
    rows = trackride.sweep(scenario, jobs=2)
    assert [without_wall(r) for r in rows] == table_rows(tmp_path / "cli" / "sweep.csv")
    assert [r["case"] for r in rows] == list(range(9))
    assert rows[3]["status"] == "failed" and "speed_kmh: must be a number" in rows[3]["error"]
    assert isinstance(rows[0]["vertical_amplitude_m"], float) and isinstance(rows[0]["steps"], int)


def test_two_threads_run_in_parallel_with_both_results_right():
    alone = {s: trackride.run(FIG4, {"speed_kmh": s, "duration_s": 2}) for s in (40, 50)}
    results = {}

    def one(speed):
        results[speed] = trackride.run(FIG4, {"speed_kmh": speed, "duration_s": 2})

    threads = [threading.Thread(target=one, args=(s,)) for s in (40, 50)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s in (40, 50):
        for name, values in alone[s].timeseries.items():
            assert np.array_equal(results[s].timeseries[name], values), (s, name)


def test_the_gil_is_released_while_a_run_computes():
    # While a thread is inside the compiled run, this thread keeps running
    # Python: it sees that thread's innermost frame parked on the call 20
    # times, 1 ms apart. Were the GIL held during the run, this thread could
    # not run at all until the call returned.
    source, first = inspect.getsourcelines(trackride.run)
    call_line = first + next(k for k, line in enumerate(source) if "_trackride.run(" in line)
    # The run is far longer than any machine computes in a second; its
    # wall-clock limit ends it after one second, whatever the speed.
    worker = threading.Thread(target=trackride.run, args=(FIG4, {"duration_s": 1e5, "amplitude_after_s": 1,
                                                                  "solver.max_wall_s": 1}),
                              kwargs={"allow_incomplete": True})
    worker.start()

    def inside_the_call():
        frame = sys._current_frames().get(worker.ident)
        return frame is not None and frame.f_code is trackride.run.__code__ and frame.f_lineno == call_line

    while worker.is_alive() and not inside_the_call():
        time.sleep(0.0005)
    seen = 0
    while seen < 20 and inside_the_call():
        seen += 1
        time.sleep(0.001)
    worker.join()
    assert seen == 20


def test_ctrl_c_stops_a_run_and_raises_keyboard_interrupt():
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # 1e5 s of simulated time take minutes on any machine; the safety
            # limit turns a missed interrupt into a SolverError instead of a hang.
            trackride.run(FIG4, {"duration_s": 1e5, "solver.max_wall_s": 30})
    finally:
        timer.cancel()


def test_help_documents_the_arguments():
    for name in ("scenario", "overrides", "allow_incomplete", "SolverError", "InputError"):
        assert name in trackride.run.__doc__
    for name in ("client", "jobs", "failed"):
        assert name in trackride.sweep.__doc__
