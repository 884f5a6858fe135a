// The studio in headless Chromium (puppeteer-core against Debian's chromium),
// opened from disk as a user would (file://). Two tests:
//  1. scripted: ?scenario=<Fig 4 with Table 1's vehicle inlined> runs on load
//     and writes summary.json's keys into #summary, with the CLI's amplitudes
//     to 1e-6 relative; every scenario in a table of ones the CLI refuses
//     (no road, a road that is not an object, text that is not JSON...)
//     writes the CLI's one-line error there, and the page still animates the
//     next run; a long run stops on "stop", or on a new request, within a
//     second or so, and shows what it has, marked incomplete.
//  2. interface: a control changed (speed, then a slider), each gives a new
//     result equal to the CLI's for the scenario the page then holds; undo
//     brings the first back; a dropped profile is inlined in the link, which
//     reproduces the run; the mobility tables take the track on the ground
//     when it is ticked. It saves a screenshot for the README.
// Prints the browser's and the CLI's integration times (a figure, not a test).
// Usage: node studio_test.mjs PAGE CLI SOURCE_DIR SCREENSHOT
import {execFileSync, spawnSync} from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import {createRequire} from "node:module";

const require = createRequire(process.env.STUDIO_NODE_MODULES + "/");
const puppeteer = require("puppeteer-core");
const [page_file, cli_arg, source, screenshot] = process.argv.slice(2);
const cli = path.resolve(cli_arg);
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "studio-"));
let failures = 0;
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) ++failures;
}
const rel = (a, b) => Math.abs(a - b) / Math.max(Math.abs(b), 1e-300);

// The CLI's summary of a scenario object (written as DIR/scenario, which is
// also the name the studio gives it in messages).
// A string is written as it is.
function cliRun(scenario, name) {
  const dir = path.join(tmp, name);
  fs.mkdirSync(dir, {recursive: true});
  fs.writeFileSync(path.join(dir, "scenario"), typeof scenario === "string" ? scenario : JSON.stringify(scenario));
  const r = spawnSync(cli, ["run", "scenario", "--out", "out"], {cwd: dir, encoding: "utf8"});
  if (r.error) throw r.error;
  if (r.status !== 0) return {error: r.stderr.trim(), status: r.status};
  return JSON.parse(fs.readFileSync(path.join(dir, "out", "summary.json"), "utf8"));
}

const browser = await puppeteer.launch({
  executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--allow-file-access-from-files"],
  userDataDir: path.join(tmp, "profile"),
});
const url = "file://" + path.resolve(page_file);
async function open(query) {
  const page = await browser.newPage();
  await page.setViewport({width: 1500, height: 1480});
  page.on("pageerror", e => check(false, "no script error on the page: " + e.message));
  const t0 = Date.now();
  await page.goto(url + (query || ""));
  return {page, t0};
}
// Waits until the page has shown `runs` results, or an error.
async function settled(page, runs) {
  await page.waitForFunction(n => document.body.dataset.state === "error" || Number(document.body.dataset.runs || 0) >= n,
                             {timeout: 120000}, runs);
  return page.$eval("#summary", e => e.textContent);
}

try {
  // ---- 1. scripted use ----
  const fig4 = JSON.parse(fs.readFileSync(path.join(source, "scenarios/paper/fig4_sine015_60kmh.json"), "utf8"));
  fig4.vehicle = JSON.parse(fs.readFileSync(path.join(source, "vehicles/paper.json"), "utf8"));
  const cliFig4 = cliRun(fig4, "fig4");
  {
    const {page, t0} = await open("?scenario=" + encodeURIComponent(JSON.stringify(fig4)));
    const text = await settled(page, 1);
    const first_ms = Date.now() - t0;
    let s = {};
    try { s = JSON.parse(text); } catch (e) { check(false, "#summary holds JSON: " + text.slice(0, 200)); }
    const keys = Object.keys(cliFig4).filter(k => !(k in s));
    check(keys.length === 0, `#summary has summary.json's keys (missing: ${keys.join(", ") || "none"})`);
    check(s.timing && s.timing.wall_time_s > 0, "#summary has timing.wall_time_s");
    for (const k of ["vertical_amplitude_m", "pitch_amplitude_rad"])
      check(rel(s[k], cliFig4[k]) <= 1e-6, `Fig 4 ${k}: browser ${s[k]} against CLI ${cliFig4[k]} ` +
                                           `(${rel(s[k], cliFig4[k]).toExponential(2)} relative, at most 1e-6)`);
    // The time series as the CLI writes it: the same header and rows, each number within 1e-6 of
    // its column's largest magnitude (libm's rounding moves a switch by nanoseconds).
    const rows = text => text.trim().split("\n").map(l => l.split(","));
    const web = rows(await page.evaluate(() => result.timeseries_csv));
    const native = rows(fs.readFileSync(path.join(tmp, "fig4", "out", "timeseries.csv"), "utf8"));
    let worst = 0;
    if (web.length === native.length)
      native[0].forEach((_, c) => {
        const scale = Math.max(...native.slice(1).map(r => Math.abs(r[c])), 1e-300);
        for (let r = 1; r < native.length; ++r) worst = Math.max(worst, Math.abs(web[r][c] - native[r][c]) / scale);
      });
    check(web[0].join() === native[0].join() && web.length === native.length && worst <= 1e-6,
          `timeseries.csv: the CLI's header and ${native.length - 1} rows, numbers within ` +
          `${worst.toExponential(1)} of their column's largest`);
    console.log(`figure: Fig 4 steps ${s.steps} and evaluations ${s.rhs_evaluations} in the browser, ` +
                `${cliFig4.steps} and ${cliFig4.rhs_evaluations} in the CLI`);
    console.log(`figure: Fig 4 integration, the page's first (cold) run in the browser ${(s.timing.wall_time_s * 1e3).toFixed(1)} ms, CLI ` +
                `${(cliFig4.timing.wall_time_s * 1e3).toFixed(1)} ms (${(s.timing.wall_time_s / cliFig4.timing.wall_time_s).toFixed(2)}x); ` +
                `first result ${first_ms} ms after the page was opened`);
    await page.close();
  }
  {
    // A shipped scenario file's text as it is: its "../../vehicles/paper.json" is the page's own.
    const text = fs.readFileSync(path.join(source, "scenarios/paper/fig4_sine015_60kmh.json"), "utf8");
    const {page} = await open("?scenario=" + encodeURIComponent(text));
    const shown = await settled(page, 1);
    let s = {};
    try { s = JSON.parse(shown); } catch (e) { /* checked below */ }
    check(rel(s.vertical_amplitude_m, cliFig4.vertical_amplitude_m) <= 1e-6,
          `a shipped scenario file's text runs with its vehicle path: ${s.vertical_amplitude_m || shown}`);
    await page.close();
  }
  {
    // Every scenario the CLI refuses, the page refuses in the CLI's words.
    const without = key => { const o = {...fig4}; delete o[key]; return JSON.stringify(o); };
    const refused = [
      ["no road", without("road")],
      ["a road that is a string", JSON.stringify({...fig4, road: "sine"})],
      ["a null road", JSON.stringify({...fig4, road: null})],
      ["a road that is a list", JSON.stringify({...fig4, road: [1]})],
      ["an unknown road type", JSON.stringify({...fig4, road: {type: "bumpy"}})],
      ["a negative amplitude", JSON.stringify({...fig4, road: {...fig4.road, amplitude_m: -0.05}})],
      ["no vehicle", without("vehicle")],
      ["a vehicle that is a number", JSON.stringify({...fig4, vehicle: 3})],
      ["a list", "[1, 2]"],
      ["text that is not JSON", "{not json"],
    ];
    for (const [what, text] of refused) {
      const cliBad = cliRun(text, "refused");
      const {page} = await open("?scenario=" + encodeURIComponent(text));
      const shown = await settled(page, 1);
      const onPage = await page.$eval("#error", e => e.textContent);
      check(cliBad.status === 2 && shown === cliBad.error && onPage === shown,
            `${what}: the page's "${shown}", the CLI's (exit ${cliBad.status}) "${cliBad.error}"`);
      await page.close();
    }
  }
  {
    // After a link that is not JSON the page goes on: a run it then makes animates.
    const {page} = await open("?scenario=" + encodeURIComponent("{not json"));
    await settled(page, 1);
    await page.$eval("#speed", e => { e.value = "30"; e.dispatchEvent(new Event("change")); });
    await page.waitForFunction(() => Number(document.body.dataset.runs || 0) >= 1, {timeout: 120000});
    const moved = await page.waitForFunction(() => Number(document.getElementById("frame").value) > 0, {timeout: 30000})
      .then(() => true, () => false);
    check(moved, "after a link that is not JSON, the next run's animation plays");
    await page.close();
  }
  {
    // A long run stops on "stop" and shows what it has; a new request stops a
    // long run and runs in its place. The bound is generous, for a busy
    // machine: the stop is asked for every 0.2 s (the figure printed).
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify({...fig4, duration_s: 100000})));
    await page.waitForFunction(() => document.body.dataset.state === "running", {timeout: 60000});
    await new Promise(r => setTimeout(r, 1000));
    let t0 = Date.now();
    await page.click("#stop");
    const s = JSON.parse(await settled(page, 1));
    const stop_ms = Date.now() - t0;
    check(s.complete === false && /interrupted by a stop request/.test(s.failure) && s.failure_t_s > 0,
          `"stop" ends a 100 000 s run, marked incomplete: ${s.failure}`);
    const rows = await page.evaluate(() => series.t_s.length);
    check(rows > 1 && stop_ms < 20000, `... ${stop_ms} ms after the click, showing its ${rows} rows to ${s.failure_t_s} s`);
    await page.$eval("#duration", e => { e.value = "100000"; e.dispatchEvent(new Event("change")); });
    await page.waitForFunction(() => document.body.dataset.state === "running", {timeout: 60000});
    await new Promise(r => setTimeout(r, 1000));
    t0 = Date.now();
    await page.$eval("#duration", e => { e.value = "4"; e.dispatchEvent(new Event("change")); });
    const next = JSON.parse(await settled(page, 2));
    const next_ms = Date.now() - t0;
    check(next.complete === true && next.duration_s === 4 && next_ms < 20000,
          `a new request (4 s) stops the 100 000 s run and gives its own result ${next_ms} ms later`);
    console.log(`figure: the studio stopped a run ${stop_ms} ms after "stop"; a new 4 s request's result came ` +
                `${next_ms} ms after it was made, during a 100 000 s run`);
    await page.close();
  }
  {
    // The traditional model: BDF needs SUNDIALS, so the browser defaults it to dopri. Its
    // penalty contact is more sensitive than the reduced model: in the CLI, atol 1e-8 made
    // 1.0000001e-8 moves Fig 4's amplitude by 3.4e-6, so 1e-5 here (the browser: 2.9e-6).
    const full = {...fig4, model: "full"};
    const cliFull = cliRun({...full, solver: {method: "dopri"}}, "full");
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify(full)));
    const s = JSON.parse(await settled(page, 1));
    check(s.solver.method === "dopri" && s.complete && rel(s.vertical_amplitude_m, cliFull.vertical_amplitude_m) <= 1e-5,
          `the traditional model runs with dopri in the browser: ${s.vertical_amplitude_m} against the CLI's ` +
          `${cliFull.vertical_amplitude_m} with dopri`);
    await page.close();
  }
  {
    // The browser's build has no SUNDIALS: a method that needs it is refused in one line.
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify({...fig4, solver: {method: "adams"}})));
    const text = await settled(page, 1);
    check(text === 'trackride: scenario: solver.method: "adams" needs SUNDIALS, which this build (the browser\'s) ' +
                   'does not have: use "auto", "dopri", "ark4" or "ark5"', `adams is refused in the browser: "${text}"`);
    await page.close();
  }
  {
    // The default, "auto" (docs/MODEL.md s13): on Table 2's 0.05 1/m road the slip mode holds
    // dopri's step, and the run is handed to ark4, in the page as in the CLI.
    const smooth = {...fig4, road: {...fig4.road, frequency_per_m: 0.05}, speed_kmh: 30};
    const cliSmooth = cliRun(smooth, "auto");
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify(smooth)));
    const s = JSON.parse(await settled(page, 1));
    check(s.solver.method === "auto" && s.complete && s.method_handovers === cliSmooth.method_handovers &&
          s.method_handovers > 0 && rel(s.vertical_amplitude_m, cliSmooth.vertical_amplitude_m) <= 1e-6,
          `auto hands over in the browser as in the CLI: ${s.method_handovers} handovers against ` +
          `${cliSmooth.method_handovers}, ${s.vertical_amplitude_m} against ${cliSmooth.vertical_amplitude_m} m`);
    await page.close();
  }
  {
    // trackride's own linearly implicit pair (docs/MODEL.md s13) runs in the page as in
    // the CLI: the same code, so Fig 4's amplitude to 1e-6 (the page's math library may
    // round differently).
    const ark = {...fig4, solver: {method: "ark5"}};
    const cliArk = cliRun(ark, "ark5");
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify(ark)));
    const s = JSON.parse(await settled(page, 1));
    check(s.solver.method === "ark5" && s.complete && rel(s.vertical_amplitude_m, cliArk.vertical_amplitude_m) <= 1e-6,
          `ark5 runs in the browser: ${s.vertical_amplitude_m} against the CLI's ${cliArk.vertical_amplitude_m}`);
    await page.close();
  }
  {
    // A vehicle with stations of its own (docs/MODEL.md s18a): the page runs
    // it as the CLI does, and the torsion slider scales a station's own bar
    // with the shared one.
    const own = JSON.parse(JSON.stringify(fig4));
    own.vehicle.road_wheels.stations = own.vehicle.road_wheels.pivot_positions_m.map(() => ({}));
    own.vehicle.road_wheels.stations[2] = {torsion_stiffness_Nm_per_rad: 240000,
      shock: {chassis_point_from_pivot_m: [-0.3, 0.6],
              damper: {extension_rate_mps: [-0.254, 0, 0.254], force_N: [-8896, 0, 2224]}}};
    own.vehicle.road_wheels.stations[4] = {bump_stop: {angle_rad: 0.45, stiffness_Nm_per_rad: 1e6}};
    const {page} = await open("?scenario=" + encodeURIComponent(JSON.stringify(own)));
    const first = JSON.parse(await settled(page, 1));
    const cliOwn = cliRun(own, "stations");
    check(rel(first.vertical_amplitude_m, cliOwn.vertical_amplitude_m) <= 1e-6 &&
          rel(first.vertical_amplitude_m, cliFig4.vertical_amplitude_m) > 1e-3 && first.stop_events === cliOwn.stop_events,
          `stations of their own run in the page as in the CLI: ${first.vertical_amplitude_m} m against the CLI's ` +
          `${cliOwn.vertical_amplitude_m} m (Fig 4: ${cliFig4.vertical_amplitude_m} m), ${first.stop_events} stop events`);
    await page.$eval('input[data-path="road_wheels.torsion_stiffness_Nm_per_rad"]', e => {
      e.value = String(0.5); e.dispatchEvent(new Event("input")); e.dispatchEvent(new Event("change"));
    });
    const second = JSON.parse(await settled(page, 2));
    const held = await page.evaluate(() => JSON.parse(new URLSearchParams(location.search).get("scenario")));
    const wheels = held.vehicle.road_wheels;
    check(wheels.torsion_stiffness_Nm_per_rad === 320000 && wheels.stations[2].torsion_stiffness_Nm_per_rad === 480000 &&
          !("torsion_stiffness_Nm_per_rad" in wheels.stations[0]),
          `the torsion slider at 0.5 doubles the shared bar and station 3's own: ${wheels.torsion_stiffness_Nm_per_rad}, ` +
          `${wheels.stations[2].torsion_stiffness_Nm_per_rad} N m/rad`);
    const cliHeld = cliRun(held, "stations-stiff");
    check(rel(second.vertical_amplitude_m, cliHeld.vertical_amplitude_m) <= 1e-6,
          `... and the page's run is the CLI's: ${second.vertical_amplitude_m} m against ${cliHeld.vertical_amplitude_m} m`);
    await page.close();
  }
  // ---- 2. the interface ----
  {
    const {page} = await open("");
    const first = JSON.parse(await settled(page, 1));
    check(first.speed_kmh === 60, "the page opens on Fig 4 at 60 km/h");
    const shipped = await page.$$eval("#vehicle option", o => o.map(e => e.value));
    check(["paper.json", "m113.json", "m113_fielded.json", "m113a.json"].every(v => shipped.includes(v)),
          `the vehicle list holds the shipped vehicles, the NG-NRMM M113A among them: ${shipped.join(", ")}`);
    const scenarioOf = () => page.evaluate(() => JSON.parse(new URLSearchParams(location.search).get("scenario")));
    // A typed speed.
    await page.$eval("#speed", e => { e.value = "30"; e.dispatchEvent(new Event("change")); });
    const second = JSON.parse(await settled(page, 2));
    const held = await scenarioOf();
    const cli30 = cliRun(held, "speed30");
    check(second.speed_kmh === 30 && held.speed_kmh === 30, "a new speed gives a new run at 30 km/h");
    check(rel(second.vertical_amplitude_m, cli30.vertical_amplitude_m) <= 1e-6,
          `... its amplitude ${second.vertical_amplitude_m} is the CLI's ${cli30.vertical_amplitude_m} for the page's scenario`);
    check(rel(second.vertical_amplitude_m, first.vertical_amplitude_m) > 1e-3, "... and differs from 60 km/h's");
    // The torsion stiffness slider to twice the vehicle's value.
    await page.$eval('input[data-path="road_wheels.torsion_stiffness_Nm_per_rad"]', e => {
      e.value = String(0.5); e.dispatchEvent(new Event("input")); e.dispatchEvent(new Event("change"));
    });
    const third = JSON.parse(await settled(page, 3));
    const stiff = await scenarioOf();
    check(stiff.vehicle.road_wheels.torsion_stiffness_Nm_per_rad === 320000,
          `the slider at 0.5 sets the stiffness to 2 x 160 kNm/rad: ${stiff.vehicle.road_wheels.torsion_stiffness_Nm_per_rad}`);
    const cliStiff = cliRun(stiff, "stiff");
    check(rel(third.pitch_amplitude_rad, cliStiff.pitch_amplitude_rad) <= 1e-6,
          `... its pitch amplitude ${third.pitch_amplitude_rad} is the CLI's ${cliStiff.pitch_amplitude_rad}`);
    // Undo twice: back to the first run.
    await page.click("#undo");
    await settled(page, 4);
    await page.click("#undo");
    const back = JSON.parse(await settled(page, 5));
    check(back.speed_kmh === 60 && back.vertical_amplitude_m === first.vertical_amplitude_m,
          `undo twice brings the first run back: ${back.vertical_amplitude_m} against ${first.vertical_amplitude_m}`);
    // The plots and the animation are drawn (not blank canvases).
    const inked = await page.evaluate(() => ["view", "plot-height", "plot-pitch", "plot-tension"].map(id => {
      const c = document.getElementById(id), d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let k = 3; k < d.length; k += 4) if (d[k] > 0) ++n;
      return n / (c.width * c.height);
    }));
    check(inked.every(f => f > 0.01), `the animation and plots are drawn (inked ${inked.map(f => f.toFixed(3)).join(", ")})`);
    // The quick mobility tables, against the CLI's rows for the same courses.
    await page.select("#mobility-set", "quick");
    const t0 = Date.now();
    await page.click("#mobility");
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.mobility), {timeout: 300000});
    const mobility_s = (Date.now() - t0) / 1e3;
    const cells = await page.$$eval("#mobility-table tr", trs => trs.slice(1).map(tr =>
      Array.from(tr.children, td => td.textContent)));
    const cliDir = path.join(tmp, "mobility");
    execFileSync(cli, ["mobility", path.join(source, "vehicles/paper.json"), "--roughness-in", "1,2", "--obstacles-in", "8",
                       "--window-m", "200", "--jobs", "2", "--out", cliDir], {stdio: "ignore"});
    const csvRows = f => fs.readFileSync(path.join(cliDir, f), "utf8").trim().split("\n").slice(1).map(l => l.split(","));
    const cliRows = csvRows("ride_limited_speed.csv").concat(csvRows("obstacle_speed.csv"));
    check(cells.length === 3, `the quick tables have 3 rows in the page: ${JSON.stringify(cells)}`);
    cliRows.forEach((r, k) => {
      const page_speed = cells[k] ? cells[k][1] : "";
      const number = t => Number(t.replace(/^(at most|above) /, "")), bound = t => t.replace(/[0-9.]+$/, "");
      const same = bound(page_speed) === bound(r[1]) && Math.abs(number(page_speed) - number(r[1])) <= 0.1;
      check(same, `mobility row ${k + 1}: the page's ${page_speed} km/h, the CLI's ${r[1]}`);
    });
    console.log(`figure: the quick mobility tables (3 courses) in the browser in ${mobility_s.toFixed(1)} s`);
    if (screenshot) await page.screenshot({path: screenshot});
    await page.close();
  }
  {
    // A dropped profile goes into the scenario, so that the link holds it: the
    // link opened anew gives the same run, which is the CLI's on the file. The
    // profile is smooth (Fig 4's sine at 5 cm, a spline), so that the browser's
    // libm cannot make the runs part as a rough road's switches can.
    const {page} = await open("");
    await settled(page, 1);
    await page.select("#road-type", "profile");
    await settled(page, 2);
    const csv = path.join(tmp, "sine profile.csv");
    const lines = ["x_m,y_m"];
    for (let k = 0; k <= 4000; ++k) lines.push(`${(0.05 * k).toFixed(2)},${(0.05 * Math.sin(0.15 * 0.05 * k)).toPrecision(9)}`);
    fs.writeFileSync(csv, lines.join("\n") + "\n");
    await (await page.$("#profile-file")).uploadFile(csv);
    await settled(page, 3);
    await page.$eval("#road-params input", e => { e.value = "spline"; e.dispatchEvent(new Event("change")); });
    const dropped = JSON.parse(await settled(page, 4));
    const linked = await page.evaluate(() => JSON.parse(new URLSearchParams(location.search).get("scenario")));
    check(!("file" in linked.road) && linked.road.x_m.length === 4001 && linked.road.y_m[4000] === Number(lines[4001].split(",")[1]),
          `a dropped profile is in the link: ${linked.road.x_m.length} of the file's 4001 points, no file name`);
    const url = await page.evaluate(() => location.search);
    await page.close();
    const again = await open(url);
    const reopened = JSON.parse(await settled(again.page, 1));
    check(reopened.vertical_amplitude_m === dropped.vertical_amplitude_m && reopened.complete,
          `... and the link opened anew reproduces the run: ${reopened.vertical_amplitude_m} m`);
    await again.page.close();
    const onFile = cliRun({...linked, road: {type: "profile", file: csv, interpolation: "spline"}}, "profile");
    check(rel(dropped.vertical_amplitude_m, onFile.vertical_amplitude_m) <= 1e-6,
          `... the CLI's on the file: ${onFile.vertical_amplitude_m} m ${onFile.error || ""}`);
  }
  {
    // "track on ground" reaches the mobility tables: the 2 in course's power at
    // 5 km/h (one run) is the CLI's for the vehicle with track.ground_contact.
    const {page} = await open("");
    await settled(page, 1);
    await page.click("#track-on-ground");
    const ground = JSON.parse(await settled(page, 2));
    check(ground.track_on_ground === true, "the box puts the track on the ground in the run");
    await page.select("#mobility-set", "quick");
    await page.click("#mobility");
    await page.waitForFunction(() => Array.from(document.querySelectorAll("#mobility-table tr"))
      .some(tr => /roughness 2 in/.test(tr.textContent)) || document.body.dataset.mobility === "error", {timeout: 300000});
    const row = await page.$$eval("#mobility-table tr", trs => trs.map(tr => Array.from(tr.children, td => td.textContent))
      .find(cells => cells[0] === "roughness 2 in") || []);
    await page.click("#mobility-cancel");
    await page.close();
    const vehicle = JSON.parse(fs.readFileSync(path.join(source, "vehicles/paper.json"), "utf8"));
    vehicle.track = {...vehicle.track, ground_contact: true};
    fs.writeFileSync(path.join(tmp, "ground.json"), JSON.stringify(vehicle));
    const cliDir = path.join(tmp, "mobility-ground");
    execFileSync(cli, ["mobility", path.join(tmp, "ground.json"), "--roughness-in", "2", "--obstacles-in", "16",
                       "--window-m", "200", "--jobs", "2", "--out", cliDir], {stdio: "ignore"});
    const cliRow = fs.readFileSync(path.join(cliDir, "ride_limited_speed.csv"), "utf8").trim().split("\n")[1].split(",");
    const power = Number((String(row[2]).match(/^([0-9.]+) W/) || [])[1]);
    check(row[1] === "at most 5" && cliRow[1] === "at most 5" && Math.abs(power - Number(cliRow[2])) <= 0.01,
          `with the track on the ground the 2 in course gives ${power} W at 5 km/h in the page, the CLI ${cliRow[2]} W`);
  }
} catch (e) {
  check(false, "the test ran to its end: " + e.message);
} finally {
  await browser.close();
  fs.rmSync(tmp, {recursive: true, force: true});
}
if (failures) {
  console.log(`studio: ${failures} failed`);
  process.exit(1);
}
console.log("studio: all passed");
