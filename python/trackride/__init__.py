"""trackride from Python: tracked-vehicle ride dynamics (the reduced model and
the penalty-contact model) on numpy arrays.

The functions take a scenario as a path to a scenario file or as a dict
shaped like one (relative files in a dict resolve against ``base_dir``, by
default the working directory), and overrides as a dict of dotted keys to
values, as the CLI's ``--set`` (``{"speed_kmh": 40, "road.amplitude_m":
0.05}``). Units are SI and in the names, as in the files.

    run(scenario, overrides=None)            -> Result (summary, timeseries)
    sweep(scenario, overrides=None, jobs=None, client=None) -> list of rows
    road(scenario, ...), trajectory(scenario, ...)          -> dict of arrays
    ride_metrics(t_s, az_mps2, ax_mps2=None, settle_s=5.0)  -> dict
    mobility(vehicles, ..., jobs=None, client=None)         -> Mobility (rows)

Errors: InputError (a ValueError) for bad input, SolverError (a
RuntimeError) for a run that could not finish, with the CLI's one-line
messages. Every simulating call releases the GIL (threads run in parallel)
and stops at the next output instant on Ctrl-C, raising KeyboardInterrupt.
"""

import json
import os

import numpy as np

from . import _mobility, _trackride
from ._mobility import Mobility

InputError = _trackride.InputError
SolverError = _trackride.SolverError
InputError.__module__ = SolverError.__module__ = "trackride"
__version__ = _trackride.version()
__all__ = ["run", "sweep", "road", "trajectory", "ride_metrics", "mobility", "Mobility", "Result", "InputError",
           "SolverError"]


class Result:
    """What one run computed.

    summary: dict, equal to the summary.json the CLI writes (its "timing"
        group measures this run).
    timeseries: dict from each column of timeseries.csv (t_s, x_m, y_m,
        pitch_rad, ..., <ride point>_az_mps2) to a float64 numpy array of its
        values, the same doubles the CLI computes (the CSV rounds them to 10
        significant digits).
    complete: False when the run stopped early (then failure says why and
        failure_t_s when, and the arrays end there).
    """

    def __init__(self, summary, timeseries, failure, failure_t_s):
        self.summary = summary
        self.timeseries = timeseries
        self.complete = not failure
        self.failure = failure
        self.failure_t_s = failure_t_s

    def __repr__(self):
        n = len(next(iter(self.timeseries.values()))) if self.timeseries else 0
        state = "complete" if self.complete else f"stopped at t = {self.failure_t_s:g} s: {self.failure}"
        return f"<trackride.Result: {n} samples, {len(self.timeseries)} columns, {state}>"


def _source(scenario, base_dir=None):
    """(text or path, is_path, name, base_dir) for the compiled functions."""
    if isinstance(scenario, (str, os.PathLike)):
        path = os.fspath(scenario)
        return path, True, path, os.path.dirname(path)
    if isinstance(scenario, dict):
        try:
            text = json.dumps(scenario, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise InputError(f"scenario: not representable as JSON: {e}") from None
        return text, False, "<scenario dict>", os.fspath(base_dir) if base_dir is not None else os.getcwd()
    raise TypeError(f"scenario must be a path or a dict, not {type(scenario).__name__}")


def _overrides(overrides):
    """The CLI's --set strings, KEY=JSON, from a dict (or an iterable of such strings)."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        out = []
        for key, value in overrides.items():
            try:
                out.append(f"{key}={json.dumps(value, allow_nan=False)}")
            except (TypeError, ValueError) as e:
                raise InputError(f"overrides: {key}: not representable as JSON: {e}") from None
        return out
    if isinstance(overrides, str):
        raise TypeError("overrides must be a dict of dotted keys to values (or a list of 'key=value' strings)")
    return [str(o) for o in overrides]


def run(scenario, overrides=None, *, base_dir=None, allow_incomplete=False):
    """Run one scenario and return its Result (summary dict, timeseries arrays).

    scenario: path to a scenario JSON file, or a dict shaped like one.
    overrides: dict of dotted keys to values, applied as the CLI's --set
        (e.g. {"speed_kmh": 40, "solver.rtol": 1e-8}).
    base_dir: where a dict's relative files (vehicle, road profile) are;
        default the working directory.
    allow_incomplete: a run the solver cannot finish raises SolverError
        with the CLI's message (its .result holds the Result up to then); with
        allow_incomplete=True it is returned instead, with
        result.complete == result.summary["complete"] == False.

    The values are those the CLI's ``trackride run`` writes to
    timeseries.csv and summary.json, bit for bit before the CSV's rounding.
    Raises InputError (a ValueError) for bad input, naming the file, the key
    and the problem; KeyboardInterrupt on Ctrl-C (the run stops first).
    """
    raw = _trackride.run(*_source(scenario, base_dir), _overrides(overrides))
    data = raw["data"]
    timeseries = {name: data[:, k] for k, name in enumerate(raw["columns"])}
    result = Result(json.loads(raw["summary"]), timeseries, raw["failure"], raw["failure_t_s"])
    if not result.complete and not allow_incomplete:
        error = SolverError(result.failure)
        error.result = result
        raise error
    return result


def _value(text):
    """A sweep.csv field as a number where it is one."""
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def sweep_row(header_fields, line):
    """One sweep.csv line as a dict: the header's keys; numbers as int or
    float, empty fields as None, status and error as strings."""
    fields = _trackride.sweep_table_fields(line)
    return {k: (v if k in ("status", "error") else _value(v)) for k, v in zip(header_fields, fields)}


def sweep(scenario, overrides=None, jobs=None, client=None, *, base_dir=None, progress=True):
    """Run every case of a scenario's "sweep" list; return the rows of sweep.csv.

    Each row is a dict with sweep.csv's keys (case, the swept keys, status,
    error, vertical_amplitude_m, ...), in case order; a failing case is a row
    with status "failed" and its error, and the others go on.
    overrides: applied to every case, as the CLI's --set.
    jobs: threads on this machine (default: every core).
    client: a dask.distributed.Client: the cases run on its cluster's
        workers instead, one task per case (a worker lost mid-sweep costs
        only its running cases, which the scheduler reruns elsewhere). The
        workers must import this same trackride and see the scenario's files
        at the same paths (a shared file system); a worker that would compute
        something else (another version, other file contents) is refused.
    progress: print a line (a bar on a terminal) per finished case to stderr
        (progress=False: quiet).

    For a sweep that writes sweep.csv and can be resumed, use
    ``python3 -m trackride sweep SCEN.json --scheduler ADDRESS --out DIR``.
    """
    src = _source(scenario, base_dir)
    sets = _overrides(overrides)
    if client is None:
        header, lines = _trackride.sweep(*src, sets, int(jobs or os.cpu_count() or 1), bool(progress))
    else:
        from . import _cluster

        header, lines = _cluster.sweep_lines(client, src, sets, progress=progress)
    fields = _trackride.sweep_table_fields(header)
    return [sweep_row(fields, line) for line in lines]


def road(scenario, overrides=None, *, step_m=0.01, from_m=None, to_m=None, base_dir=None):
    """The scenario's road profile f(x): {"x_m": array, "y_m": array}.

    The grid is from_m, from_m + step_m, ... up to to_m (m); the default range
    is the one the scenario's run visits. The values of ``trackride road``.
    """
    return _trackride.road(*_source(scenario, base_dir), _overrides(overrides), float(step_m), from_m, to_m)


def trajectory(scenario, overrides=None, *, step_m=0.001, from_m=None, to_m=None, base_dir=None):
    """The nominal wheel-centre trajectory (paper Sec. 2): {"x_m", "y_m",
    "normal_angle_rad", "slope", "curvature_per_m" (the quintic's node
    curvatures, 0 for the cubic): arrays, "wheel_radius_m": float, "fit":
    "cubic" or "quintic"}; the grid and its default as road(). The values of
    ``trackride trajectory``."""
    return _trackride.trajectory(*_source(scenario, base_dir), _overrides(overrides), float(step_m), from_m, to_m)


def ride_metrics(t_s, az_mps2, ax_mps2=None, settle_s=5.0):
    """ISO 2631-1 ride metrics of a uniformly sampled acceleration signal.

    t_s: times, s (uniform, at least 400 Hz, at least settle_s + 1 s); az_mps2
    (and optionally ax_mps2): accelerations, m/s^2; settle_s: how long the
    filters run on the signal before the metrics' window opens (ISO 2631-1
    measures a steady signal; ``--settle-s`` of the CLI). Returns the dict
    ``trackride ride-metrics`` writes: {"vertical": {"aw_rms_mps2",
    "vdv_mps175", "mtvv_mps2", "crest_factor", "absorbed_power_W",
    "peak_accel_g"}, "longitudinal": {...} (with ax_mps2), "duration_s",
    "sample_rate_hz"}. docs/RIDE.md defines each.
    """
    return json.loads(_trackride.ride_metrics(np.asarray(t_s, dtype=np.float64), np.asarray(az_mps2, dtype=np.float64),
                                              None if ax_mps2 is None else np.asarray(ax_mps2, dtype=np.float64),
                                              float(settle_s)))


def mobility(vehicles, *, roughness_in=None, obstacles_in=None, courses=None, only_courses=False, spectrum="minus2",
             window_m=800.0, top_speed_kmh=70.0, point="driver", names=None, jobs=None, client=None, progress=True,
             as_frame=None):
    """NRMM-style ride limits (docs/RIDE.md s4), as ``trackride mobility``:
    the speed at 6 W absorbed power on RMS-roughness courses and measured
    courses, and at 2.5 g over half-round obstacles.

    vehicles: a vehicle file's path or a vehicle dict, or a list of them (a
        fleet: every vehicle drives every course, all in one pool). Files are
        named by their stems as the CLI names them ("vehicles/m113.json" is
        "m113"), dicts by `names` (a list, one per vehicle) or "vehicle" /
        "vehicle<k>".
    roughness_in, obstacles_in: the levels, in (default the CLI's: 0.5 to 4
        and 4 to 16); courses: measured courses, "FILE:RATING_IN" strings or
        (file, rating_in) pairs; only_courses: no generated roughness
        courses or obstacles.
    spectrum ("minus2" or "krc"), window_m, top_speed_kmh, point: the CLI's
        --spectrum, --window-m, --top-speed-kmh, --point.
    jobs: threads on this machine (default: every core).
    client: a dask.distributed.Client: each course is a task on its cluster
        (a course's runs stay together, sharing its road and trajectory); a
        task carries what it drives, so the workers need no shared files, but
        they must import this same trackride version.
    progress: a line per finished course on stderr (the CLI's lines).
    as_frame: rows as a pandas DataFrame (True), a numpy structured array
        (False), or a DataFrame where pandas is installed (None).

    Returns a Mobility (its rows, one per vehicle and course, are the CLI's
    bit for bit: the doubles of its rows/*.json). Every input is read and
    checked before any course runs: bad input raises InputError naming the
    file and key (or the option, as the CLI names it); a course whose run
    fails is a row with ok False and its reason in "error".
    """
    s = _mobility.study(vehicles, roughness_in, obstacles_in, courses, only_courses, spectrum, window_m,
                        top_speed_kmh, point, names)
    return _mobility.run(s, jobs, client, progress, as_frame, top_speed_kmh)
