#!/usr/bin/env python3
"""The steppers' table of docs/PERFORMANCE.md (issue 38): every shipped scenario,
two M113 courses and the traditional model, each `solver.method` against its own
model's rtol 1e-9 run; or, with --cap, each at max_step_s 5 and 50 ms.

  python3 tools/stepper_table.py [--trackride build/trackride] [--max-step-s S] [--cap]

Prints a Markdown table. Wall times are the median of 3 and as noisy as the machine."""
import argparse
import json
import os
import statistics
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def m113_course(tmp, rms_in):
    """The M113's 2 in roughness course of `trackride mobility vehicles/m113.json`, at its
    5 km/h, cut to 60 s (rms_in 0.01: the same course nearly flat)."""
    path = os.path.join(tmp, f"m113_{rms_in}in.json")
    with open(path, "w") as f:
        json.dump({"vehicle": os.path.join(ROOT, "vehicles", "m113.json"), "speed_kmh": 5.0,
                   "duration_s": 60, "amplitude_after_s": 5, "output_interval_s": 0.01,
                   "road": {"type": "rms_course", "rms_in": rms_in, "seed": 1, "start_m": 20.0,
                            "length_m": 917.0}}, f)
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trackride", default=os.path.join(ROOT, "build", "trackride"))
    ap.add_argument("--max-step-s", type=float)
    ap.add_argument("--cap", action="store_true", help="max_step_s 5 against 50 ms")
    ap.add_argument("--methods", default="dopri,ark4,ark5,auto", help="comma-separated solver.method values")
    a = ap.parse_args()
    methods = a.methods.split(",")
    tmp = tempfile.mkdtemp(prefix="stepper_table_")
    out = os.path.join(tmp, "out")

    def run(scen, sets):
        args = [a.trackride, "run", scen, "--out", out]
        for s in sets:
            args += ["--set", s]
        subprocess.run(args, check=True, capture_output=True)
        with open(os.path.join(out, "summary.json")) as f:
            return json.load(f)

    cases = []
    for d in ("paper", "examples"):
        for f in sorted(os.listdir(os.path.join(ROOT, "scenarios", d))):
            if f.endswith(".json"):
                cases.append((os.path.join(ROOT, "scenarios", d, f), [], f[:-5]))
    cases.append((m113_course(tmp, 2.0), [], "M113 2 in course, 5 km/h, 60 s"))
    cases.append((m113_course(tmp, 0.01), [], "M113 0.01 in course, 5 km/h, 60 s"))
    if not a.cap:
        cases.append((os.path.join(ROOT, "scenarios", "paper", "table2_sine02_30kmh.json"), ['model="full"'],
                      "table2_sine02 traditional"))
    rel = lambda x, ref: (x - ref) / ref
    if a.cap:
        print("| run | method | steps at 5 / 50 ms | switches at 5 / 50 ms | corner impacts 5 / 50 | "
              "height amplitude moved | pitch amplitude moved |\n|---|---|---|---|---|---|---|")
        for scen, sets, name in cases:
            for m in methods:
                p, q = run(scen, sets + [f'solver.method="{m}"']), run(scen, sets + [f'solver.method="{m}"',
                                                                                     "solver.max_step_s=0.05"])
                print(f"| {name} | {m} | {p['steps']} / {q['steps']} | {p['contact_switches']} / "
                      f"{q['contact_switches']} | {p['corner_impacts']} / {q['corner_impacts']} | "
                      f"{rel(q['vertical_amplitude_m'], p['vertical_amplitude_m']):+.1e} | "
                      f"{rel(q['pitch_amplitude_rad'], p['pitch_amplitude_rad']):+.1e} |", flush=True)
        return
    cap = [f"solver.max_step_s={a.max_step_s}"] if a.max_step_s else []
    print("| run | method | steps | rejected | evaluations | handovers | wall ms (median of 3) | height amplitude vs "
          "rtol 1e-9 | pitch amplitude vs rtol 1e-9 |\n|---|---|---|---|---|---|---|---|---|")
    for scen, sets, name in cases:
        full = any("full" in s for s in sets)
        ref = run(scen, sets + [f'solver.method="{"bdf" if full else "dopri"}"', "solver.rtol=1e-9",
                                "solver.atol=1e-11"])
        for m in (["bdf"] if full else []) + methods:
            runs = [run(scen, sets + cap + [f'solver.method="{m}"']) for _ in range(3)]
            s = runs[-1]
            wall = statistics.median(r["timing"]["wall_time_s"] * 1e3 for r in runs)
            print(f"| {name} | {m} | {s['steps']} | {s['error_test_failures']} | "
                  f"{s['rhs_evaluations'] + s['root_evaluations']} | {s['method_handovers']} | {wall:.1f} | "
                  f"{rel(s['vertical_amplitude_m'], ref['vertical_amplitude_m']):+.1e} | "
                  f"{rel(s['pitch_amplitude_rad'], ref['pitch_amplitude_rad']):+.1e} |", flush=True)


if __name__ == "__main__":
    main()
