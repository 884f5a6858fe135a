"""Sweeps and mobility studies on a Dask cluster: one task per sweep case or
mobility course, the rows gathered as tasks finish. The client plans
(cases and their fingerprints; a study's inputs, read once); each worker runs
its case from the scenario's text and checks that it computes what was
planned, or its course from everything the course drives."""

import os
import sys
import time
import uuid


def run_case(text, name, base_dir, sets, index, values, overrides, fingerprint):
    """A worker's task: case `index`'s sweep.csv line (its failure, if any, is
    in the row; an exception means the worker cannot run the sweep)."""
    from . import _trackride

    return index, _trackride.sweep_case_row(text, name, base_dir, sets, index, values, overrides, fingerprint)


def run_course(text):
    """A worker's task: one mobility course's row (a dict; a failed run is
    in the row, an exception means the worker cannot run the study)."""
    from . import _trackride

    return _trackride.mobility_task_row(text)


class _Progress:
    """A line per finished task off a terminal, a counter on one."""

    def __init__(self, total, already, enabled, unit="cases"):
        self.total, self.done, self.failed = total, already, 0
        self.enabled, self.unit = enabled, unit
        self.tty = sys.stderr.isatty()
        self.t0 = time.monotonic()

    def update(self, label, ok):
        self.done += 1
        self.failed += not ok
        if not self.enabled:
            return
        rate = self.done / max(time.monotonic() - self.t0, 1e-9)
        if self.tty:
            end = "\n" if self.done == self.total else ""
            sys.stderr.write(f"\r{self.done}/{self.total} {self.unit}, {rate:.2f}/s, {self.failed} failed   {end}")
        else:
            sys.stderr.write(f"{label} ({self.done}/{self.total}) {'ok' if ok else 'FAILED'}\n")
        sys.stderr.flush()


def _run_all(client, fn, tasks, on_result, bar, name):
    """Submits fn(*args) for each (index, args) of `tasks` and calls
    on_result(index, result) as each finishes. A task that raises cancels
    the rest and is raised."""
    from distributed import as_completed

    tag = uuid.uuid4().hex[:8]
    futures = {client.submit(fn, *args, key=f"trackride-{name}-{index}-{tag}", pure=False): index
               for index, args in tasks}
    try:
        for future in as_completed(futures):
            on_result(futures[future], future.result(), bar)
    finally:
        client.cancel(list(futures))


def gather(client, text, name, base_dir, sets, cases, on_line, progress=True, already=0, total=None):
    """Runs `cases` ((index, values, overrides, fingerprint) tuples) on the
    client's workers, calling on_line(index, line) once per case as it
    finishes. A task that raises (a worker refusing the sweep, or a case
    whose workers died three times) cancels the rest and is raised."""

    def done(_, result, bar):
        index, line = result
        on_line(index, line)
        bar.update(f"case {index}", ",failed," not in line)

    tasks = [(index, (text, name, base_dir, sets, index, values, overrides, fingerprint))
             for index, values, overrides, fingerprint in cases]
    bar = _Progress(total if total is not None else len(cases), already, progress)
    _run_all(client, run_case, tasks, done, bar, "case")


def mobility_rows(client, study, todo=None, on_row=None, progress=True, already=0, total=None):
    """Rows of a study (trackride.mobility's compiled study), one task per
    (vehicle, course slot) of `todo` (default: all, in the study's order);
    on_row(vehicle, slot, row) is called as each finishes. Returns the rows
    in todo's order."""
    if todo is None:
        todo = [(v, c) for v in range(len(study.names)) for c in range(study.courses)]
    tasks = [(k, (study.task_text(v, c),)) for k, (v, c) in enumerate(todo)]
    rows = [None] * len(tasks)

    def done(index, row, bar):
        rows[index] = row
        if on_row:
            on_row(*todo[index], row)
        bar.update(f"{row['vehicle']}: {row['course']}", row["ok"])

    bar = _Progress(total if total is not None else len(tasks), already, progress, "courses")
    _run_all(client, run_course, tasks, done, bar, "course")
    return rows


def sweep_lines(client, src, sets, progress=False):
    """(header, lines in case order) of a whole sweep run on the client."""
    from . import _trackride

    path_or_text, is_path, name, base_dir = src
    if is_path:  # the workers read the same file by its absolute path
        path_or_text = name = os.path.abspath(path_or_text)
        base_dir = os.path.dirname(name)
    header, text, cases = _trackride.plan(path_or_text, is_path, name, base_dir, sets)
    lines = [None] * len(cases)

    def keep(index, line):
        lines[index] = line

    gather(client, text, name, base_dir, sets, cases, keep, progress)
    return header, lines
