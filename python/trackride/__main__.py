"""python3 -m trackride sweep SCEN.json --scheduler tcp://HOST:8786 --out DIR
   python3 -m trackride mobility VEH.json... --scheduler tcp://HOST:8786 --out DIR

A sweep on a Dask cluster into DIR/sweep.csv: the same table, manifest,
partial table and --resume rules as ``trackride sweep`` (the directory is the
library's SweepDirectory), the cases run on the cluster's workers. A mobility
study likewise: the directory of ``trackride mobility`` (the library's
MobilityDirectory: rows, tables, mobility.csv, --resume and --shard), each
course a task on the cluster.
Exit status: 0, 1 when some cases or courses failed (their rows say why), 2
for bad input, 130 when interrupted (finished rows kept for --resume).
"""

import argparse
import os
import sys
import time

from . import InputError, _cluster, _mobility, _trackride


def sweep_command(args):
    from distributed import Client

    path = os.path.abspath(args.scenario)  # the workers read it by this path
    try:
        client = Client(args.scheduler, timeout=args.connect_timeout_s)
    except OSError as e:  # before anything is written in DIR
        raise InputError(f"--scheduler: {e}") from None
    with client:
        store = _trackride.SweepStore(path, True, path, os.path.dirname(path), args.set, args.out, args.resume,
                                      args.shard or "")
        todo = store.todo()
        print(f"sweep {args.scenario}: {store.total} cases ({store.done} done before) on {args.scheduler}",
              file=sys.stderr)
        t0 = time.monotonic()
        try:
            _cluster.gather(client, store.scenario_text, path, os.path.dirname(path), args.set, todo, store.record,
                            progress=True, already=store.done, total=store.total)
        except KeyboardInterrupt:
            print(f"\ntrackride: sweep interrupted: {store.done} of {store.total} cases done, kept in "
                  f"{store.partial_path}; the rest did not run (rerun with --resume)", file=sys.stderr)
            return 130
    failed = store.finish()
    print(f"{args.scenario}: {store.total} cases ({len(todo)} run now, {failed} failed) in "
          f"{time.monotonic() - t0:.2f} s -> {store.table_path}")
    return 1 if failed else 0


def mobility_command(args):
    from distributed import Client

    levels = {}
    for key in ("roughness_in", "obstacles_in"):
        text = getattr(args, key)
        try:
            levels[key] = None if text is None else [float(x) for x in text.split(",")]
        except ValueError:
            raise InputError(f"command line: --{key.replace('_', '-')}: not a comma-separated list of numbers: "
                             f"{text[:80]}") from None
    study = _mobility.study([os.path.abspath(v) for v in args.vehicles], levels["roughness_in"], levels["obstacles_in"],
                            [_absolute_course(c) for c in args.course], args.only_courses, args.spectrum,
                            args.window_m, args.top_speed_kmh, args.point, None, args.shard)
    try:
        client = Client(args.scheduler, timeout=args.connect_timeout_s)
    except OSError as e:  # before anything is written in DIR
        raise InputError(f"--scheduler: {e}") from None
    with client:
        store = _trackride.MobilityStore(study, args.out, args.resume)
        todo = store.todo()
        print(f"mobility {len(study.names)} vehicles: {store.total} courses ({store.done} done before) on "
              f"{args.scheduler}", file=sys.stderr)
        t0 = time.monotonic()
        try:
            _cluster.mobility_rows(client, study, todo, store.record, progress=True, already=store.done,
                                   total=store.total)
        except KeyboardInterrupt:
            print(f"\ntrackride: mobility interrupted: {store.done} of {store.total} courses done and kept in "
                  f"{args.out}; no table written (rerun with --resume)", file=sys.stderr)
            return 130
        written, failed = store.finish()
    where = " -> " + ", ".join(written) if written else f" -> {args.out} (shard {args.shard}; join the shards " \
        "with trackride mobility-merge)"
    print(f"mobility: {store.total} courses ({len(todo)} run now, {failed} failed) in "
          f"{time.monotonic() - t0:.1f} s{where}")
    return 1 if failed else 0


def _absolute_course(text):
    """FILE:RATING_IN with FILE absolute: the workers get the profile itself,
    but a row names its course by the file's stem either way."""
    file, sep, rating = text.rpartition(":")
    return f"{os.path.abspath(file)}:{rating}" if sep and file else text


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m trackride", description=__doc__.split("\n\n")[0])
    # The library's version: the studio's, and the one the sweeps' fingerprints hold.
    parser.add_argument("--version", action="version", version=f"trackride {_trackride.version()}")
    commands = parser.add_subparsers(dest="command", required=True)
    sweep = commands.add_parser("sweep", help="run a scenario's sweep on a Dask cluster; writes DIR/sweep.csv")
    sweep.add_argument("scenario", help="scenario JSON file with a \"sweep\" list")
    sweep.add_argument("--scheduler", required=True, help="the Dask scheduler's address, e.g. tcp://HOST:8786")
    sweep.add_argument("--out", required=True, help="output directory")
    sweep.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override a scenario key in every case")
    sweep.add_argument("--resume", action="store_true", help="skip the cases DIR already has")
    sweep.add_argument("--shard", help="run only the K-th of N shares of the cases (K/N)")
    sweep.add_argument("--connect-timeout-s", type=float, default=30.0, help="how long to wait for the scheduler")
    mobility = commands.add_parser("mobility", help="a mobility study of one or more vehicles on a Dask cluster; "
                                   "writes the directory `trackride mobility` writes")
    mobility.add_argument("vehicles", nargs="+", help="vehicle JSON files, named by their stems")
    mobility.add_argument("--scheduler", required=True, help="the Dask scheduler's address, e.g. tcp://HOST:8786")
    mobility.add_argument("--out", required=True, help="output directory")
    mobility.add_argument("--roughness-in", dest="roughness_in", help="RMS roughness of the courses, in (0.5,1,...)")
    mobility.add_argument("--obstacles-in", dest="obstacles_in", help="half-round heights, in (4,6,...)")
    mobility.add_argument("--course", action="append", default=[], metavar="FILE:RATING_IN", help="a measured course")
    mobility.add_argument("--only-courses", action="store_true", help="only the --course courses")
    mobility.add_argument("--spectrum", default="minus2", help="minus2 or krc")
    mobility.add_argument("--window-m", type=float, default=800.0, help="measured stretch of a roughness course, m")
    mobility.add_argument("--top-speed-kmh", type=float, default=70.0, help="the vehicles' top speed")
    mobility.add_argument("--point", default="driver", help="the ride point")
    mobility.add_argument("--resume", action="store_true", help="keep the courses DIR already has")
    mobility.add_argument("--shard", help="run only the K-th of N shares of the study's courses (K/N)")
    mobility.add_argument("--connect-timeout-s", type=float, default=30.0, help="how long to wait for the scheduler")
    args = parser.parse_args(argv)
    try:
        return sweep_command(args) if args.command == "sweep" else mobility_command(args)
    except InputError as e:
        print(f"trackride: {e}", file=sys.stderr)
        return 2
    except (OSError, RuntimeError) as e:  # an unwritable directory, a worker refusing the sweep
        print(f"trackride: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
