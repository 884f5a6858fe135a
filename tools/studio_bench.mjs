// The studio's figures (docs/PERFORMANCE.md), in headless chromium against the
// CLI on the same machine in one run: Fig 4's integration (summary.json's
// timing.wall_time_s) five times each, alternated, the browser's after its
// code has tiered up (its cold first run also given); the first result of a fresh
// page load; both M113 mobility tables in the browser.
// Usage: STUDIO_NODE_MODULES=build-web/npm/node_modules node tools/studio_bench.mjs PAGE CLI SOURCE_DIR
import {spawnSync} from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import {createRequire} from "node:module";

const puppeteer = createRequire(path.resolve(process.env.STUDIO_NODE_MODULES) + "/")("puppeteer-core");
const [page_file, cli, source] = process.argv.slice(2);
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "studio-bench-"));
const fig4 = JSON.parse(fs.readFileSync(path.join(source, "scenarios/paper/fig4_sine015_60kmh.json"), "utf8"));
fig4.vehicle = JSON.parse(fs.readFileSync(path.join(source, "vehicles/paper.json"), "utf8"));
fs.writeFileSync(path.join(tmp, "fig4.json"), JSON.stringify(fig4));
const browser = await puppeteer.launch({executablePath: "/usr/bin/chromium", headless: true,
                                        args: ["--no-sandbox", "--disable-gpu"], userDataDir: path.join(tmp, "profile")});
const url = "file://" + path.resolve(page_file);
const median = a => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];
const web = [], native = [], first = [], cold = [], warm = [];
for (let k = 0; k < 5; ++k) {
  const page = await browser.newPage();
  const t0 = Date.now();
  await page.goto(url + "?scenario=" + encodeURIComponent(JSON.stringify(fig4)));
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), {timeout: 60000});
  first.push(Date.now() - t0);
  cold.push(JSON.parse(await page.$eval("#summary", e => e.textContent)).timing.wall_time_s * 1e3);
  // The same run again in the same worker: its code tiered up (V8 starts WebAssembly on a baseline compiler).
  for (let r = 0; r < 3; ++r)
    warm.push(await page.evaluate(async text => JSON.parse((await call({kind: "run", scenario: text})).out.summary_json)
                                                .timing.wall_time_s * 1e3, JSON.stringify(fig4)));
  web.push(warm[warm.length - 1]);
  await page.close();
  spawnSync(cli, ["run", path.join(tmp, "fig4.json"), "--out", path.join(tmp, "out")]);
  native.push(JSON.parse(fs.readFileSync(path.join(tmp, "out/summary.json"), "utf8")).timing.wall_time_s * 1e3);
}
console.log(`Fig 4 integration, medians of 5 alternated: browser ${median(web).toFixed(1)} ms, CLI ${median(native).toFixed(1)} ms ` +
            `(${(median(web) / median(native)).toFixed(2)}x); first result ${median(first)} ms after opening the page`);
console.log(`  the page's first run (cold) ${cold.map(v => v.toFixed(1)).join(" ")} ms; warm runs ${warm.map(v => v.toFixed(1)).join(" ")}`);
console.log(`  browser ${web.map(v => v.toFixed(1)).join(" ")}; CLI ${native.map(v => v.toFixed(1)).join(" ")}; first ${first.join(" ")}`);
for (const vehicle of process.env.STUDIO_BENCH_MOBILITY === "0" ? [] : ["m113.json", "m113_fielded.json"]) {
  const page = await browser.newPage();
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.state === "done", {timeout: 60000});
  await page.select("#vehicle", vehicle);
  await page.select("#mobility-set", "full");
  const t0 = Date.now();
  await page.click("#mobility");
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.mobility), {timeout: 900000});
  console.log(`${vehicle}: both mobility tables in ${((Date.now() - t0) / 1e3).toFixed(1)} s: ` +
              (await page.$eval("#mobility-status", e => e.textContent)));
  console.log((await page.$$eval("#mobility-table tr", trs => trs.map(tr => tr.textContent))).join("\n"));
  await page.close();
}
await browser.close();
fs.rmSync(tmp, {recursive: true, force: true});
