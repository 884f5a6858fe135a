"""trackride.mobility: the CLI's mobility tables of one vehicle or several,
on this machine's threads or a Dask cluster (one task per course)."""

import json
import os

import numpy as np

from . import _trackride

# The rows' columns: (name, numpy type). Speeds and metrics are the doubles
# the CLI's rows/*.json hold; a failed row has NaN there and its reason in
# "error". "scenario" is the determining run's scenario as a dict (None for
# a failed row).
COLUMNS = [("vehicle", object), ("table", object), ("course", object), ("level_in", "f8"), ("speed_kmh", "f8"),
           ("metric", "f8"), ("unit", object), ("runs", "i8"), ("ok", "?"), ("limited", "?"), ("at_lowest", "?"),
           ("profile_rms_in", "f8"), ("error", object), ("scenario", object)]
TABLES = ("roughness", "obstacle", "measured")
DEFAULT_ROUGHNESS_IN = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)
DEFAULT_OBSTACLES_IN = (4.0, 6.0, 8.0, 10.0, 12.0, 16.0)


class Mobility:
    """What trackride.mobility computed.

    rows: one row per vehicle and course, in the CLI's order (vehicle after
        vehicle; roughness courses, obstacles, measured courses): a pandas
        DataFrame, or a numpy structured array without pandas (or with
        as_frame=False), with the columns of COLUMNS: vehicle, table
        ("roughness", "obstacle", "measured"), course (the CLI's file stem:
        roughness_1p5in, obstacle_8in, course_<name>), level_in, speed_kmh
        (where the limit is reached, the top speed if it is not), metric (the
        run's absorbed power, W, or peak, g: unit), runs, ok, limited,
        at_lowest, profile_rms_in (a measured course's own RMS, else NaN),
        error (a failed course's reason, as the CLI gives it) and scenario
        (the determining run's scenario as a dict, a file `trackride run`
        takes once written out).
    ride, obstacle, measured: the rows of each table (as the CLI's
        ride_limited_speed.csv, obstacle_speed.csv, measured_course_speed.csv,
        with the vehicle column).
    failures: [(vehicle, course, reason)] of the failed rows.
    vehicles: the vehicles' names, in order.
    top_speed_kmh: the study's top speed.
    """

    def __init__(self, records, names, top_speed_kmh, as_frame):
        self.vehicles = list(names)
        self.top_speed_kmh = top_speed_kmh
        self.failures = [(r["vehicle"], r["course"], r["error"]) for r in records if not r["ok"]]
        self.rows = _table(records, as_frame)
        for t in TABLES:
            setattr(self, "ride" if t == "roughness" else t, self.rows[self.rows["table"] == t])

    def speed_text(self, row):
        """A row's speed as the CLI's tables write it: "12.34", "above 70",
        "at most 5" or "failed"."""
        if not row["ok"]:
            return "failed"
        if row["at_lowest"]:
            return f"at most {row['speed_kmh']:g}"
        if row["limited"]:
            return f"{row['speed_kmh']:.2f}"
        return f"above {self.top_speed_kmh:g}"

    def __repr__(self):
        return (f"<trackride.Mobility: {len(self.vehicles)} vehicles, {len(self.rows)} rows, "
                f"{len(self.failures)} failed>")


def _record(raw):
    """A compiled row as a plain dict with the columns' types."""
    r = dict(raw)
    r["scenario"] = json.loads(r["scenario"]) if r["ok"] else None
    if not r["ok"]:
        r["speed_kmh"] = r["metric"] = float("nan")
    if r["table"] != "measured":
        r["profile_rms_in"] = float("nan")
    return r


def _table(records, as_frame):
    if as_frame is None:
        try:
            import pandas  # noqa: F401
            as_frame = True
        except ImportError:
            as_frame = False
    names = [c for c, _ in COLUMNS]
    if as_frame:
        import pandas

        return pandas.DataFrame({c: [r[c] for r in records] for c in names}, columns=names).astype(
            {c: t for c, t in COLUMNS if t is not object})
    a = np.empty(len(records), dtype=COLUMNS)
    for k, r in enumerate(records):
        a[k] = tuple(r[c] for c in names)
    return a


def _vehicle_sources(vehicles, names):
    """(name, path or JSON text, is_path) for each vehicle: files named by
    their stems (as the CLI names them), dicts by `names` or "vehicle" /
    "vehicle<k>" (k from 1, in a list)."""
    single = isinstance(vehicles, (str, os.PathLike, dict))
    items = [vehicles] if single else list(vehicles)
    if names is not None:
        names = list(names)
        if len(names) != len(items):
            raise _trackride.InputError(f"arguments: names: {len(names)} names for {len(items)} vehicles")
    out = []
    for k, v in enumerate(items):
        if isinstance(v, (str, os.PathLike)):
            path = os.fspath(v)
            name = names[k] if names else _trackride.mobility_name(path)
            out.append((name, path, True))
        elif isinstance(v, dict):
            try:
                text = json.dumps(v, allow_nan=False)
            except (TypeError, ValueError) as e:
                raise _trackride.InputError(f"vehicle: not representable as JSON: {e}") from None
            name = names[k] if names else ("vehicle" if single else f"vehicle{k + 1}")
            out.append((name, text, False))
        else:
            raise TypeError(f"a vehicle must be a path or a dict, not {type(v).__name__}")
    return out


def _courses(courses):
    """--course's FILE:RATING_IN strings or (file, rating) pairs as pairs."""
    out = []
    for c in courses or ():
        if isinstance(c, (str, os.PathLike)):
            text = os.fspath(c)
            file, sep, rating = text.rpartition(":")
            try:
                if not sep or not file:
                    raise ValueError
                out.append((file, float(rating)))
            except ValueError:
                raise _trackride.InputError(f'arguments: courses: expects FILE:RATING_IN (the rating in inches), '
                                            f'got "{text[:80]}"') from None
        else:
            file, rating = c
            out.append((os.fspath(file), float(rating)))
    return out


def study(vehicles, roughness_in, obstacles_in, courses, only_courses, spectrum, window_m, top_speed_kmh, point,
          names, shard=""):
    """The compiled study, every input read and checked (InputError)."""
    pairs = _courses(courses)
    if only_courses:
        if not pairs:
            raise _trackride.InputError("arguments: only_courses: needs at least one course")
        roughness_in, obstacles_in = (), ()
    levels = [list(map(float, DEFAULT_ROUGHNESS_IN if roughness_in is None else roughness_in)),
              list(map(float, DEFAULT_OBSTACLES_IN if obstacles_in is None else obstacles_in))]
    return _trackride.MobilityStudy(_vehicle_sources(vehicles, names), levels[0], levels[1], pairs,
                                    str(spectrum), float(window_m), float(top_speed_kmh), str(point), shard or "")


def run(s, jobs, client, progress, as_frame, top_speed_kmh):
    if client is None:
        raw = s.run(int(jobs or os.cpu_count() or 1), bool(progress))
    else:
        from . import _cluster

        raw = _cluster.mobility_rows(client, s, progress=progress)
    return Mobility([_record(r) for r in raw], s.names, float(top_speed_kmh), as_frame)
