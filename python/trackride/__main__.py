"""python3 -m trackride sweep SCEN.json --scheduler tcp://HOST:8786 --out DIR

A sweep on a Dask cluster into DIR/sweep.csv: the same table, manifest,
partial table and --resume rules as ``trackride sweep`` (the directory is the
library's SweepDirectory), the cases run on the cluster's workers.
Exit status: 0, 1 when some cases failed (their rows say why), 2 for bad
input, 130 when interrupted (finished rows kept for --resume).
"""

import argparse
import os
import sys
import time

from . import InputError, _cluster, _trackride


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
    args = parser.parse_args(argv)
    try:
        return sweep_command(args)
    except InputError as e:
        print(f"trackride: {e}", file=sys.stderr)
        return 2
    except (OSError, RuntimeError) as e:  # an unwritable directory, a worker refusing the sweep
        print(f"trackride: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
