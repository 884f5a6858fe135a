#!/usr/bin/python3
"""Pictures and a summary table of the paper's scenarios (run by tools/run-paper.sh).

Usage: plot_paper.py RESULTS_DIR VEHICLE_JSON
Reads RESULTS_DIR/<scenario>/{timeseries.csv,summary.json} and fig5_sweep.csv;
writes fig4.png, table2.png, fig5.png, fig6_7_pit_snapshots.png, fig8.png,
pit_contacts.png and summary.md into RESULTS_DIR.
"""
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

out = Path(sys.argv[1])
vehicle = json.loads(Path(sys.argv[2]).read_text())


def load(name):
    d = out / name
    return (np.genfromtxt(d / "timeseries.csv", delimiter=",", names=True),
            json.loads((d / "summary.json").read_text()))


def save(fig, name):
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    print(f"picture: {out / name}")


# Fig 4: y_c and pitch over 4 s, sine 0.15 1/m at 60 km/h.
ts, sm = load("fig4_sine015_60kmh")
fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
ax[0].plot(ts["t_s"], ts["y_m"])
ax[0].set_ylabel("y_c (m)")
ax[1].plot(ts["t_s"], np.degrees(ts["pitch_rad"]))
ax[1].set_ylabel("pitch (deg, nose up +)")
ax[1].set_xlabel("t (s)")
ax[0].set_title(f"Fig 4: sine 0.15 1/m, A = 0.05 m, 60 km/h; p-p after 1 s "
                f"{sm['vertical_amplitude_m']:.3f} m, {math.degrees(sm['pitch_amplitude_rad']):.2f} deg",
                fontsize=10)
save(fig, "fig4.png")

# Table 2 roads at 30 km/h.
paper = {"0.05": (0.10, 0.17), "0.2": (0.37, 0.45), "0.5": (0.07, 0.13)}
rows = []
fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for k, (tag, w) in enumerate([("005", "0.05"), ("02", "0.2"), ("05", "0.5")]):
    ts, sm = load(f"table2_sine{tag}_30kmh")
    ax[k].plot(ts["t_s"], ts["y_m"])
    ax[k].axvline(sm["amplitude_after_s"], color="0.6", ls=":")
    ax[k].set_ylabel("y_c (m)")
    ax[k].set_title(f"omega = {w} 1/m: peak-to-peak {sm['vertical_amplitude_m']:.3f} m "
                    f"(paper: reduced {paper[w][0]}, traditional {paper[w][1]})", fontsize=9)
    rows.append((w, sm, paper[w]))
ax[-1].set_xlabel("t (s)")
save(fig, "table2.png")

# Fig 5: amplitude against road frequency.
sweep = np.genfromtxt(out / "fig5_sweep.csv", delimiter=",", names=True)
fig, ax = plt.subplots(figsize=(8, 4.5))
for v, style in [(30, "o-"), (60, "s-")]:
    sel = sweep[sweep["speed_kmh"] == v]
    ax.plot(sel["frequency_per_m"], sel["vertical_amplitude_m"], style, label=f"{v} km/h")
ax.axhline(0.1, color="0.7", ls="--", label="road peak-to-peak 2A")
ax.axvline(1 / 4.2, color="0.5", ls=":", label="1 / (first-to-last bar spacing 4.2 m)")
ax.set_xlabel("road frequency omega (1/m)")
ax.set_ylabel("peak-to-peak y_c after 4 s (m)")
ax.set_title("Fig 5: vertical amplitude against road frequency (A = 0.05 m)")
ax.legend()
save(fig, "fig5.png")


# Figs 6-7: snapshots of the pit crossing, the vehicle drawn from its state.
def road_height(x, spec):
    return -spec["depth_m"] * np.exp(-(x - spec["center_m"]) ** 2 / spec["sigma2_m2"])


def rot(psi, p):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])


def band(circles):
    """Lower tangents, the top run and wrap arcs, as trackride computes them."""
    pts = []
    n = len(circles)
    tangents = []
    for j in range(n):
        (a, ra), (b, rb) = circles[j], circles[(j + 1) % n]
        d = b - a
        dist = np.hypot(*d)
        e = d / dist
        cb = (ra - rb) / dist
        m = cb * e + math.sqrt(1 - cb * cb) * np.array([e[1], -e[0]])
        tangents.append((a + ra * m, b + rb * m, m))
    for j in range(n):
        c, r = circles[j]
        m_in, m_out = tangents[j - 1][2], tangents[j][2]
        a0, a1 = math.atan2(m_in[1], m_in[0]), math.atan2(m_out[1], m_out[0])
        wrap = math.atan2(m_in[0] * m_out[1] - m_in[1] * m_out[0], m_in @ m_out)
        if j in (0, n - 1) and wrap < -math.pi / 2:
            wrap += 2 * math.pi
        for t in np.linspace(0, 1, 12):
            pts.append(c + r * np.array([math.cos(a0 + wrap * t), math.sin(a0 + wrap * t)]))
        pts.append(tangents[j][0])
        pts.append(tangents[j][1])
    pts.append(pts[0])
    return np.array(pts)


def draw_vehicle(ax, row, names, spec, colour):
    c = np.array([row["x_m"], row["y_m"]])
    psi = row["pitch_rad"]
    rw = vehicle["road_wheels"]
    circles = [(c + rot(psi, vehicle["sprocket"]["position_m"]), vehicle["sprocket"]["radius_m"])]
    for i, p in enumerate(rw["pivot_positions_m"], start=1):
        th = row[f"alpha{i}_rad"] + psi
        w = c + rot(psi, p) - rw["arm_length_m"] * np.array([math.cos(th), math.sin(th)])
        circles.append((w, rw["radius_m"]))
        ax.plot(*zip(c + rot(psi, p), w), color=colour, lw=1)
    circles.append((c + rot(psi, vehicle["idler"]["position_m"]), vehicle["idler"]["radius_m"]))
    for k, (centre, r) in enumerate(circles):
        airborne = 0 < k < len(circles) - 1 and row[f"contact{k}"] == 0
        ax.add_patch(plt.Circle(centre, r, fill=airborne, color="C3" if airborne else colour, lw=1))
    b = band(circles)
    ax.plot(b[:, 0], b[:, 1], color=colour, lw=1.5)
    hull = np.array([[-3.2, -0.5], [3.3, -0.3], [3.1, 0.6], [-3.0, 0.6], [-3.2, -0.5]])
    ax.plot(*np.array([c + rot(psi, p) for p in hull]).T, color=colour, lw=1)


cases = [("pit_10kmh", "10 km/h", [2.4, 3.3, 4.0, 4.8, 5.8]),
         ("pit_30kmh", "30 km/h", [0.8, 1.1, 1.35, 1.6, 1.95])]
fig, axes = plt.subplots(len(cases), 5, figsize=(15, 5.2))
for row_axes, (name, label, times) in zip(axes, cases):
    ts, sm = load(name)
    spec = sm["road"]
    for ax, t in zip(row_axes, times):
        k = int(np.argmin(np.abs(ts["t_s"] - t)))
        xc = ts["x_m"][k]
        x = np.linspace(xc - 5, xc + 5, 800)
        ax.fill_between(x, road_height(x, spec), -2.3, color="0.85")
        ax.plot(x, road_height(x, spec), color="0.3", lw=1)
        draw_vehicle(ax, ts[k], ts.dtype.names, spec, "C0")
        ax.set_aspect("equal")
        ax.set_xlim(xc - 4.2, xc + 4.2)
        ax.set_ylim(-2.2, 2.2)
        ax.set_title(f"{label}, t = {ts['t_s'][k]:.2f} s", fontsize=9)
        ax.tick_params(labelsize=7)
fig.suptitle("Figs 6-7: crossing a pit 2 m deep (filled wheels: airborne)", fontsize=11)
save(fig, "fig6_7_pit_snapshots.png")

# Fig 8: vertical and pitch response crossing the pit, against position.
fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
pits = {}
for name, label in [("pit_10kmh", "10 km/h"), ("pit_30kmh", "30 km/h")]:
    ts, sm = load(name)
    pits[label] = sm
    ax[0].plot(ts["x_m"], ts["y_m"], label=label)
    ax[1].plot(ts["x_m"], np.degrees(ts["pitch_rad"]), label=label)
ax[0].set_ylabel("y_c (m)")
ax[1].set_ylabel("pitch (deg)")
ax[1].set_xlabel("x_c (m); pit centre at 10 m")
ax[0].legend()
ax[0].set_title("Fig 8: crossing the pit")
save(fig, "fig8.png")

# Wheel loads and contact over the pit at 30 km/h.
ts, sm = load("pit_30kmh")
fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
for i in range(1, 7):
    ax[0].plot(ts["t_s"], ts[f"normal_force{i}_N"] / 1e3, label=f"wheel {i}")
    ax[1].plot(ts["t_s"], ts[f"contact{i}"] * 0.8 + i, drawstyle="steps-post")
ax[0].set_ylabel("F_N (kN)")
ax[0].legend(ncol=3, fontsize=8)
ax[1].set_ylabel("wheel (raised: on road)")
ax[1].set_xlabel("t (s)")
ax[0].set_title("Pit at 30 km/h: road-wheel loads and contact")
save(fig, "pit_contacts.png")

# summary.md
lines = ["# trackride: the paper's scenarios", "",
         "Produced by `make demo` (tools/run-paper.sh). Amplitudes are peak-to-peak of the",
         "chassis centre-of-mass height y_c after the start-up window `amplitude_after_s`.", "",
         "## Table 2 (sine roads, A = 0.05 m, 30 km/h, 10 s)", "",
         "| omega (1/m) | trackride reduced (m) | paper reduced (m) | paper traditional (m) | pitch p-p (deg) | switches | integration (s) |",
         "|---|---|---|---|---|---|---|"]
for w, sm, (pr, pt) in rows:
    lines.append(f"| {w} | {sm['vertical_amplitude_m']:.4f} | {pr} | {pt} | "
                 f"{math.degrees(sm['pitch_amplitude_rad']):.2f} | {sm['contact_switches']} | {sm['wall_time_s']:.4f} |")
ts, sm = load("fig4_sine015_60kmh")
lines += ["", "## Fig 4 (sine 0.15 1/m, 60 km/h, 4 s)", "",
          f"peak-to-peak y_c after 1 s: {sm['vertical_amplitude_m']:.4f} m; pitch "
          f"{math.degrees(sm['pitch_amplitude_rad']):.2f} deg; {sm['contact_switches']} contact switches; "
          f"integration {sm['wall_time_s']*1e3:.1f} ms ({sm['steps']} steps, {sm['rhs_evaluations']} rhs).",
          "", "## Pit (2 m deep, sigma^2 = 0.5 m^2), Figs 6-8", "",
          "| speed | y_c peak-to-peak (m) | min y_c (m) | max abs pitch (deg) | switches | final x (m) |",
          "|---|---|---|---|---|---|"]
for label, sm in pits.items():
    lines.append(f"| {label} | {sm['vertical_amplitude_m']:.4f} | {sm['min_y_m']:.4f} | "
                 f"{math.degrees(sm['max_abs_pitch_rad']):.2f} | {sm['contact_switches']} | {sm['final_x_m']:.2f} |")
lines += ["", "## Fig 5 sweep", "", "| omega (1/m) | 30 km/h (m) | 60 km/h (m) |", "|---|---|---|"]
for w in sorted(set(sweep["frequency_per_m"])):
    a = {int(r["speed_kmh"]): r["vertical_amplitude_m"] for r in sweep if r["frequency_per_m"] == w}
    lines.append(f"| {w:.2f} | {a[30]:.4f} | {a[60]:.4f} |")
lines += ["", "Pictures: fig4.png, table2.png, fig5.png, fig6_7_pit_snapshots.png, fig8.png, pit_contacts.png."]
(out / "summary.md").write_text("\n".join(lines) + "\n")
print(f"summary: {out / 'summary.md'}")
