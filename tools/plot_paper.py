#!/usr/bin/python3
"""The paper's figures and the results page, from trackride's outputs (run by tools/run-paper.sh).

Usage: plot_paper.py RESULTS_DIR
Reads RESULTS_DIR/<scenario>/{timeseries.csv,summary.json,scene.json} (reduced model),
RESULTS_DIR/full/<scenario>/... (traditional model), RESULTS_DIR/validation/*.csv,
RESULTS_DIR/fig5/sweep.csv, RESULTS_DIR/mobility/mobility.csv (every vehicle of the study) and
RESULTS_DIR/timings.csv.
Writes fig4, table2, fig5, fig6_7_pit_snapshots, fig8, pit_contacts and mobility as PNG and SVG,
summary.md and index.html.
"""
import csv
import html
import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PAPER_TABLE2 = {0.05: (0.10, 0.17), 0.2: (0.37, 0.45), 0.5: (0.07, 0.13)}
TABLE2 = [("table2_sine005_30kmh", 0.05), ("table2_sine02_30kmh", 0.2), ("table2_sine05_30kmh", 0.5)]
PIT_CASES = [("pit_10kmh", "10 km/h"), ("pit_30kmh", "30 km/h")]


class Results:
    """One results directory: where runs are read from and figures go."""

    def __init__(self, out):
        self.out = Path(out)
        self.figures = []  # (stem, caption) in the order drawn

    def run_dir(self, name, model="reduced"):
        return self.out / name if model == "reduced" else self.out / "full" / name

    def load(self, name, model="reduced"):
        d = self.run_dir(name, model)
        return (np.genfromtxt(d / "timeseries.csv", delimiter=",", names=True),
                json.loads((d / "summary.json").read_text()))

    def save(self, fig, stem, caption):
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(self.out / f"{stem}.{ext}", dpi=110)
        plt.close(fig)
        self.figures.append((stem, caption))
        print(f"figure: {self.out / stem}.png, .svg")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def table2_validation(r):
    """The validation study's Table 2 rows, by road frequency."""
    return {float(row["frequency_per_m"]): row for row in read_csv(r.out / "validation" / "table2.csv")}


def fig4(r):
    """Fig 4: y_c and pitch, sine 0.15 1/m at 60 km/h, both models."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for model, style in [("reduced", "-"), ("full", "--")]:
        ts, sm = r.load("fig4_sine015_60kmh", model)
        ax[0].plot(ts["t_s"], ts["y_m"], style, label=f"{model}: p-p {sm['vertical_amplitude_m']:.3f} m")
        ax[1].plot(ts["t_s"], np.degrees(ts["pitch_rad"]), style,
                   label=f"{model}: p-p {math.degrees(sm['pitch_amplitude_rad']):.2f} deg")
    ax[0].set_ylabel("y_c (m)")
    ax[1].set_ylabel("pitch (deg, nose up +)")
    ax[1].set_xlabel("t (s)")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8)
    ax[0].set_title("Fig 4: sine 0.15 1/m, A = 0.05 m, 60 km/h (peak-to-peak after 1 s)", fontsize=10)
    r.save(fig, "fig4", "Fig 4: chassis height and pitch on the 0.15 1/m sine road at 60 km/h, "
         "reduced (solid) and traditional (dashed) models.")


def table2_figure(r):
    """Table 2: time histories, and both models' amplitudes and times beside the paper's."""
    val = table2_validation(r)
    fig = plt.figure(figsize=(11, 7))
    grid = fig.add_gridspec(3, 2, width_ratios=[1.6, 1])
    for k, (name, w) in enumerate(TABLE2):
        a = fig.add_subplot(grid[k, 0])
        for model, style in [("reduced", "-"), ("full", "--")]:
            ts, sm = r.load(name, model)
            a.plot(ts["t_s"], ts["y_m"], style, lw=1, label=model)
        a.axvline(sm["amplitude_after_s"], color="0.6", ls=":")
        a.set_ylabel("y_c (m)")
        a.set_title(f"omega = {w} 1/m", fontsize=9)
        if k == 0:
            a.legend(fontsize=8)
    a.set_xlabel("t (s)")
    ws = [w for _, w in TABLE2]
    x = np.arange(len(ws))
    a = fig.add_subplot(grid[0:2, 1])
    bars = [("trackride reduced", [float(val[w]["reduced_amplitude_m"]) for w in ws]),
            ("trackride reduced, paper's eq 19", [float(val[w]["reduced_paper_model_amplitude_m"]) for w in ws]),
            ("trackride traditional", [float(val[w]["full_amplitude_m"]) for w in ws]),
            ("paper reduced", [PAPER_TABLE2[w][0] for w in ws]),
            ("paper traditional", [PAPER_TABLE2[w][1] for w in ws])]
    for j, (label, v) in enumerate(bars):
        a.bar(x + (j - 2) * 0.16, v, 0.16, label=label)
    a.set_xticks(x, [str(w) for w in ws])
    a.set_ylabel("peak-to-peak y_c (m)")
    a.set_title("Table 2 amplitudes (30 km/h, A = 0.05 m)", fontsize=9)
    a.legend(fontsize=7)
    a = fig.add_subplot(grid[2, 1])
    a.bar(x - 0.15, [1e3 * float(val[w]["reduced_integration_s"]) for w in ws], 0.3, label="reduced")
    a.bar(x + 0.15, [1e3 * float(val[w]["full_integration_s"]) for w in ws], 0.3, label="traditional")
    a.set_xticks(x, [str(w) for w in ws])
    a.set_xlabel("omega (1/m)")
    a.set_ylabel("integration (ms)")
    a.legend(fontsize=7)
    r.save(fig, "table2", "Table 2: chassis height on the three sine roads at 30 km/h in both models, "
         "amplitudes beside the paper's, and integration times measured in one run.")


def fig5(r):
    """Fig 5: amplitude against road frequency, from the parallel sweep."""
    sweep = [row for row in read_csv(r.out / "fig5" / "sweep.csv") if row["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for v, style in [(30, "o-"), (60, "s-")]:
        sel = sorted((float(row["road.frequency_per_m"]), float(row["vertical_amplitude_m"]))
                     for row in sweep if float(row["speed_kmh"]) == v)
        if sel:
            ax.plot(*zip(*sel), style, ms=3, label=f"{v} km/h")
    ax.axhline(0.1, color="0.7", ls="--", label="road peak-to-peak 2A")
    ax.axvline(1 / 4.2, color="0.4", ls=":", label="omega_0 = 1 / 4.2 m = 0.238 1/m (first-to-last bar)")
    ax.set_xlabel("road frequency omega (1/m)")
    ax.set_ylabel("peak-to-peak y_c (m)")
    ax.set_title("Fig 5: vertical amplitude against road frequency (A = 0.05 m)")
    ax.legend(fontsize=8)
    r.save(fig, "fig5", "Fig 5: vertical amplitude against road frequency at 30 and 60 km/h (reduced model), "
         "with the 4.2 m torsion-bar spacing marked.")


def draw_frame(a, scene, k, colour):
    """One frame of a scene: hull, arms, wheels (airborne ones red), sprocket, idler, band."""
    f, veh = scene["frames"][k], scene["vehicle"]
    cx, cy, psi = f["c"]
    c, s = math.cos(psi), math.sin(psi)
    hull = np.array([[cx + c * p[0] - s * p[1], cy + s * p[0] + c * p[1]] for p in veh["hull"] + veh["hull"][:1]])
    a.plot(hull[:, 0], hull[:, 1], color=colour, lw=0.8)
    ends = [(f["s"], veh["sprocket_radius_m"]), (f["i"], veh["idler_radius_m"])]
    if veh["sprocket_at_front"]:  # the band loop runs rear circle, wheels, front circle
        ends.reverse()
    centres = [ends[0][0]] + [w[:2] for w in f["w"]] + [ends[1][0]]
    radii = [ends[0][1]] + [veh["wheel_radius_m"]] * len(f["w"]) + [ends[1][1]]
    for i, w in enumerate(f["w"]):
        a.plot([f["p"][i][0], w[0]], [f["p"][i][1], w[1]], color="0.2", lw=1.2)
        airborne = w[2] == 0
        a.add_patch(plt.Circle(w[:2], veh["wheel_radius_m"], fill=airborne, color="C3" if airborne else colour,
                               lw=1, alpha=0.6 if airborne else 1))
    for centre, r in ends:
        a.add_patch(plt.Circle(centre, r, fill=False, color="0.3", lw=1))
    band, n = [], len(centres)
    for j in range(n):
        arrive = f["band"][(j - 1) % n][2:]
        a0 = math.atan2(arrive[1] - centres[j][1], arrive[0] - centres[j][0])
        for t in np.linspace(0, 1, 13):
            ang = a0 + f["wrap"][j] * t
            band.append([centres[j][0] + radii[j] * math.cos(ang), centres[j][1] + radii[j] * math.sin(ang)])
        band += [f["band"][j][:2], f["band"][j][2:]]
    band.append(band[0])
    band = np.array(band)
    a.plot(band[:, 0], band[:, 1], color="k", lw=1.2)


def pit_snapshots(r):
    """Figs 6-7: snapshots of the pit crossing, drawn from the run's own geometry (scene.json)."""
    fig, axes = plt.subplots(len(PIT_CASES), 5, figsize=(15, 5.4))
    for row_axes, (name, label) in zip(axes, PIT_CASES):
        scene = json.loads((r.run_dir(name) / "scene.json").read_text())
        t = np.array(scene["t_s"])
        xs = np.array([f["c"][0] for f in scene["frames"]])
        road = np.array(scene["road"])
        # Five instants from the first wheel reaching the pit (x = 10 m - 3 m) to the last leaving it.
        targets = np.linspace(7.0, 13.0, 5)
        for a, xt in zip(row_axes, targets):
            k = int(np.argmin(np.abs(xs - xt)))
            xc = xs[k]
            a.fill_between(road[:, 0], road[:, 1], -2.3, color="0.88")
            a.plot(road[:, 0], road[:, 1], color="0.3", lw=1)
            draw_frame(a, scene, k, "C0")
            a.set_aspect("equal")
            a.set_xlim(xc - 4.2, xc + 4.2)
            a.set_ylim(-2.2, 2.6)
            a.set_title(f"{label}, t = {t[k]:.2f} s", fontsize=9)
            a.tick_params(labelsize=7)
    fig.suptitle("Figs 6-7: crossing the pit, 2 m deep (filled red wheels: airborne)", fontsize=11)
    r.save(fig, "fig6_7_pit_snapshots", "Figs 6-7: the pit crossing at 10 and 30 km/h: road, chassis outline "
         "(schematic), arms, wheels (airborne ones in red) and the track band, from the run's own geometry.")


def fig8(r):
    """Fig 8: vertical and pitch response crossing the pit, both speeds, both models."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for name, label in PIT_CASES:
        for model, style in [("reduced", "-"), ("full", "--")]:
            ts, sm = r.load(name, model)
            ax[0].plot(ts["x_m"], ts["y_m"], style, label=f"{label}, {model}")
            ax[1].plot(ts["x_m"], np.degrees(ts["pitch_rad"]), style, label=f"{label}, {model}")
    ax[0].set_ylabel("y_c (m)")
    ax[1].set_ylabel("pitch (deg)")
    ax[1].set_xlabel("x_c (m); pit centre at 10 m")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Fig 8: crossing the pit")
    r.save(fig, "fig8", "Fig 8: chassis height and pitch crossing the pit at 10 and 30 km/h, both models.")


def pit_contacts(r):
    """Wheel loads and contact over the pit at 30 km/h."""
    ts, sm = r.load("pit_30kmh")
    n = sum(1 for c in ts.dtype.names if c.startswith("contact"))
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for i in range(1, n + 1):
        ax[0].plot(ts["t_s"], ts[f"normal_force{i}_N"] / 1e3, label=f"wheel {i}")
        ax[1].plot(ts["t_s"], ts[f"contact{i}"] * 0.8 + i, drawstyle="steps-post")
    ax[0].set_ylabel("F_N (kN)")
    ax[0].legend(ncol=3, fontsize=8)
    ax[1].set_ylabel("wheel (raised: on road)")
    ax[1].set_xlabel("t (s)")
    ax[0].set_title("Pit at 30 km/h: road-wheel loads and contact (reduced model)")
    r.save(fig, "pit_contacts", "Road-wheel loads and contact states crossing the pit at 30 km/h.")


# The demo's vehicles' labels; any other vehicle of the study is labelled by its name.
MOBILITY_LABELS = {"paper": "Table 1's vehicle", "m113": "M113", "m113_fielded": "M113, compliant wheels",
                   "m113a": "M113A (NG-NRMM benchmark)"}


def mobility_vehicles(r):
    """(name, label) of every vehicle of the mobility study's long table, in its order."""
    names = list(dict.fromkeys(row["vehicle"] for row in read_csv(r.out / "mobility" / "mobility.csv")))
    return [(v, MOBILITY_LABELS.get(v, v)) for v in names]


def mobility_rows(r, vehicle, table):
    """(level, kind, speed, text) of each of a vehicle's rows of a table ("roughness" or "obstacle") of
    the long table mobility.csv: kind "limit" (speed is where the limit is reached), "above" or
    "at most" (speed is the bound: the top speed, or the slowest tried) or "failed" (speed None;
    text gives the reason)."""
    rows = []
    for row in read_csv(r.out / "mobility" / "mobility.csv"):
        if row["vehicle"] != vehicle or row["table"] != table:
            continue
        level, text, unit = float(row["level_in"]), row["speed_kmh"], row["unit"]
        if text == "failed":
            rows.append((level, "failed", None, "failed: " + row["scenario"]))
            continue
        metric = float(row["metric"])
        for kind in ("above", "at most"):
            if text.startswith(kind + " "):
                rows.append((level, kind, float(text[len(kind) + 1:]), f"{text} ({metric:.3g} {unit})"))
                break
        else:
            # A row whose own run misses its limit by more than 2 % is a jump of
            # the metric across it (a rigid wheel's impact sampled, docs/RIDE.md §4).
            limit = 6.0 if unit == "W" else 2.5
            note = f" ({metric:.3g} {unit}: a jump, not a crossing)" if abs(metric / limit - 1) > 0.02 else ""
            rows.append((level, "limit", float(text), text + note))
    return rows


# How each kind of row is drawn: a limit found as a line with dots; a bound as
# a triangle at the bound, pointing the way the limit lies; a failure as a
# cross on the axis.
MOBILITY_MARKERS = {"above": ("^", "limit above the top speed"), "at most": ("v", "limit at or below the slowest speed"),
                    "failed": ("x", "course failed (see the table)")}


def mobility(r):
    """Speed at 6 W against RMS roughness, and at 2.5 g against half-round height, every row drawn."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.6))
    for k, (table, xlabel, title) in enumerate([
            ("roughness", "RMS roughness (in)", "Ride-limited speed (6 W at the driver)"),
            ("obstacle", "half-round height (in)", "Obstacle speed (2.5 g at the driver)")]):
        for n, (vehicle, label) in enumerate(mobility_vehicles(r)):
            colour = f"C{n}"
            rows = sorted(mobility_rows(r, vehicle, table))
            # A line joins neighbouring levels whose limit was found, never across a bounded or failed row.
            segment, labelled = [], False
            for x, kind, v, _ in rows + [(None, "end", None, "")]:
                if kind == "limit":
                    segment.append((x, v))
                    continue
                if segment:
                    ax[k].plot(*zip(*segment), "o-", color=colour, label=None if labelled else label)
                    segment, labelled = [], True
            for kind, (marker, meaning) in MOBILITY_MARKERS.items():
                points = [(x, 0.0 if v is None else v) for x, kd, v, _ in rows if kd == kind]
                if points:  # the second vehicle's hollow, so that both show where they coincide
                    ax[k].plot(*zip(*points), marker, color=colour, markersize=10 - 3 * n, linestyle="none",
                               markerfacecolor=colour if n == 0 else "none", markeredgewidth=1.5,
                               label=f"{label}: {meaning}")
        ax[k].set_xlabel(xlabel)
        ax[k].set_ylabel("speed (km/h)")
        ax[k].set_ylim(bottom=0)
        ax[k].set_title(title)
        ax[k].grid(alpha=0.3)
        # Where it hides the fewest points: four vehicles' legend is large.
        ax[k].legend(fontsize=6.5, loc="best", framealpha=0.6)
    r.save(fig, "mobility", "NRMM-style ride limits from `trackride mobility` (reduced model). Dots: the speed where "
           "the limit is reached; triangles: bounded rows drawn at their bound (up: not reached below the top speed; "
           "down: reached at the slowest speed tried already); crosses: failed courses (the table gives the reason).")


def result_tables(r, t_start):
    """(heading, column names, rows) of every table the results pages show."""
    val = table2_validation(r)
    ws = [w for _, w in TABLE2]
    table2_rows = [[str(w), f"{float(val[w]['reduced_amplitude_m']):.4f}",
                    f"{float(val[w]['reduced_paper_model_amplitude_m']):.4f}", f"{float(val[w]['full_amplitude_m']):.4f}",
                    str(PAPER_TABLE2[w][0]), str(PAPER_TABLE2[w][1]),
                    f"{1e3 * float(val[w]['reduced_integration_s']):.1f}", f"{1e3 * float(val[w]['full_integration_s']):.1f}",
                    f"{float(val[w]['time_ratio_full_over_reduced']):.1f}"] for w in ws]
    table2_head = ["omega (1/m)", "reduced (m)", "reduced, paper's eq 19 (m)", "traditional (m)", "paper reduced (m)",
                   "paper traditional (m)",
                   "reduced (ms)", "traditional (ms)", "time ratio"]
    other_head = ["scenario", "model", "y_c peak-to-peak (m)", "pitch peak-to-peak (deg)", "min y_c (m)",
                  "contact changes", "integration (ms)"]
    other_rows = []
    for name in ["fig4_sine015_60kmh", "pit_10kmh", "pit_30kmh"]:
        for model in ["reduced", "full"]:
            _, sm = r.load(name, model)
            other_rows.append([name, model, f"{sm['vertical_amplitude_m']:.4f}",
                               f"{math.degrees(sm['pitch_amplitude_rad']):.2f}", f"{sm['min_y_m']:.4f}",
                               str(sm["contact_switches"]), f"{1e3 * sm['timing']['wall_time_s']:.1f}"])
    conv = read_csv(r.out / "validation" / "convergence.csv")
    conv_head = ["scenario", "k (N/m)", "inertia scale", "reduced A (m)", "traditional A (m)", "|dA|/A", "max dy (mm)"]
    conv_rows = [[row["scenario"], f"{float(row['road_stiffness_N_per_m']):.0e}", row["wheel_inertia_scale"],
                  f"{float(row['reduced_amplitude_m']):.4f}", f"{float(row['full_amplitude_m']):.4f}",
                  f"{100 * float(row['amplitude_relative_difference']):.2f} %", f"{1e3 * float(row['max_dy_m']):.2f}"]
                 for row in conv]
    m113_head = ["scenario", "reduced A (m)", "traditional A (m)", "reduced pitch p-p (deg)", "traditional pitch p-p (deg)"]
    m113_rows = []
    for name in ["table2_sine005_30kmh", "table2_sine02_30kmh", "table2_sine05_30kmh", "pit_30kmh"]:
        sm = {m: json.loads((r.out / "m113" / m / name / "summary.json").read_text()) for m in ("reduced", "full")}
        m113_rows.append([name, f"{sm['reduced']['vertical_amplitude_m']:.4f}", f"{sm['full']['vertical_amplitude_m']:.4f}",
                          f"{math.degrees(sm['reduced']['pitch_amplitude_rad']):.2f}",
                          f"{math.degrees(sm['full']['pitch_amplitude_rad']):.2f}"])
    mobility_tables = []
    vehicles = mobility_vehicles(r)
    for table, head in [("roughness", "6 W speed (km/h)"), ("obstacle", "2.5 g speed (km/h)")]:
        levels = sorted({row[0] for v, _ in vehicles for row in mobility_rows(r, v, table)})
        by_vehicle = {v: {x: t for x, _, _, t in mobility_rows(r, v, table)} for v, _ in vehicles}
        mobility_tables.append(([("RMS roughness (in)" if table == "roughness" else "half-round (in)")] +
                                [f"{label}: {head}" for _, label in vehicles],
                                [[f"{x:g}"] + [by_vehicle[v].get(x, "") for v, _ in vehicles] for x in levels]))
    timings = [[row["study"], f"{float(row['seconds']):.1f}"] for row in read_csv(r.out / "timings.csv")]
    timings.append(["figures and this page", f"{time.monotonic() - t_start:.1f}"])
    return [("Table 2 (sine roads, A = 0.05 m, 30 km/h)", table2_head, table2_rows),
            ("Fig 4 and the pit", other_head, other_rows),
            ("Convergence of the traditional model to the reduced one", conv_head, conv_rows),
            ("The M113 (vehicles/m113.json), 30 km/h", m113_head, m113_rows),
            ("Ride-limited speed", *mobility_tables[0]),
            ("Obstacle speed", *mobility_tables[1]),
            ("Time per study", ["study", "s"], timings)]


def md_table(head, rows):
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(row) + " |" for row in rows]


def write_summary_md(r, tables):
    """summary.md: every table in Markdown."""
    lines = ["# trackride: the paper's scenarios", "",
             "Produced by `make demo`. Amplitudes are peak-to-peak of the chassis height y_c after the "
             "start-up window."]
    for heading, head, rows in tables:
        lines += ["", f"## {heading}", ""] + md_table(head, rows)
    (r.out / "summary.md").write_text("\n".join(lines) + "\n")


def html_table(head, rows):
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def write_index_html(r, tables):
    """index.html: the tables, the figures and links to every animation."""
    tables = {heading: html_table(head, rows) for heading, head, rows in tables}
    animations = []
    for d in sorted(p for p in r.out.glob("**/animation.html")):
        rel = d.relative_to(r.out)
        animations.append(f'<li><a href="{html.escape(str(rel))}">{html.escape(str(rel.parent))}</a></li>')
    figures = "".join(f'<figure><img src="{s}.png" alt="{html.escape(c)}"><figcaption>{html.escape(c)} '
                      f'(<a href="{s}.svg">SVG</a>)</figcaption></figure>' for s, c in r.figures)
    studio = ('<h2>Studio</h2><p><a href="studio/index.html">trackride studio</a>: the simulator in the browser. '
              'Pick a vehicle and a road, move the sliders, and every change re-runs at once; '
              'the mobility tables run there too.</p>') if (r.out / "studio" / "index.html").exists() else ""
    page = f"""<!DOCTYPE html>
    <html lang="en"><head><meta charset="utf-8"><title>trackride results</title>
    <style>body{{font:14px sans-serif;margin:24px;max-width:1200px}} table{{border-collapse:collapse;margin:8px 0 20px}}
    td,th{{border:1px solid #bbb;padding:3px 8px;text-align:right}} th{{background:#eee}} img{{max-width:100%;border:1px solid #ddd}}
    figure{{margin:16px 0 28px}}</style></head><body>
    <h1>trackride: the paper's studies</h1>
    <p>Sun et al., reduced dynamic model of a tracked vehicle (J. Dynamics and Control, 2025), regenerated by
    <code>make demo</code>. "Traditional" is trackride's penalty-contact model (<code>model: full</code>).
    Amplitudes are peak-to-peak of the chassis height after the start-up window.</p>
    <h2>Table 2</h2>{tables["Table 2 (sine roads, A = 0.05 m, 30 km/h)"]}
    <h2>Fig 4 and the pit</h2>{tables["Fig 4 and the pit"]}
    <h2>Convergence of the traditional model to the reduced one</h2>{tables["Convergence of the traditional model to the reduced one"]}
    <h2>The M113 (vehicles/m113.json), 30 km/h</h2>{tables["The M113 (vehicles/m113.json), 30 km/h"]}
    <h2>Ride limits (<code>trackride mobility</code>, docs/RIDE.md)</h2>
    <p>The speed at which the driver absorbs 6 W on RMS-roughness courses, and at which a half-round
    obstacle gives the driver 2.5 g, bracketed and narrowed on speed to 0.1 km/h (the power by predicting its crossing, the peak by bisection). Each row's determining run is in
    <code>mobility/&lt;vehicle&gt;/scenarios/</code>.</p>
    <h3>Ride-limited speed</h3>{tables["Ride-limited speed"]}
    <h3>Obstacle speed</h3>{tables["Obstacle speed"]}
    <p>More: <a href="validation/validation.md">validation/validation.md</a> (speed at matched accuracy),
    <a href="summary.md">summary.md</a>, <a href="fig5/sweep.csv">fig5/sweep.csv</a>.</p>
    <h2>Figures</h2>
    {figures}
    {studio}
    <h2>Animations</h2><p>Each replays a run offline: play/pause, time slider, speed.</p><ul>{"".join(animations)}</ul>
    <h2>Time per study</h2>{tables["Time per study"]}
    </body></html>
    """
    (r.out / "index.html").write_text(page)
    print(f"page: {r.out / 'index.html'}")


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    t_start = time.monotonic()
    r = Results(argv[1])
    for figure in (fig4, table2_figure, fig5, pit_snapshots, fig8, pit_contacts, mobility):
        figure(r)
    tables = result_tables(r, t_start)
    write_summary_md(r, tables)
    write_index_html(r, tables)


if __name__ == "__main__":
    main(sys.argv)
