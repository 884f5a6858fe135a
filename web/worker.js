// trackride studio's Web Worker: the compiled library (createTrackride, inlined
// just before this script by web/pack.cmake) answering the page's messages,
// one at a time, so that the page never blocks on a run.
//   {id, kind: "file", name, text}      writes /studio/<name> (a dropped vehicle or profile)
//   {id, kind: "vehicles", files}       writes the shipped vehicles ({name: text}) where a shipped
//                                       scenario's path finds them: vehicles/<name> and
//                                       ../../vehicles/<name> from /studio
//   {id, kind: "profile", name, text}   writes it and reads it as a profile: {id, kind, out: {ok, x_m, y_m | error}}
//   {id, kind: "run", scenario, tokens} runs it: {id, kind, out: {ok, error | failure, summary_json,
//                                       timeseries_csv, scene_json (or null) | discarded}, ms}; the
//                                       page revokes the blob URLs `tokens` to stop the run, and
//                                       to discard its outputs (studio.cpp)
//   {id, kind: "mobility", vehicle, options}  the tables: {id, kind, text (studio.cpp's JSON), ms}
//   {id, kind: "defaults"}              the mobility tables' default courses
"use strict";
const library = createTrackride().then(lib => {
  lib.FS.mkdir("/studio");
  return lib;
});

// A dropped file's name as the file system holds it: letters, digits, ".", "-", "_".
function safeName(name) {
  return String(name).replace(/[^A-Za-z0-9._-]/g, "_").replace(/^\.+/, "_") || "file";
}

onmessage = async event => {
  const lib = await library;
  const m = event.data;
  const t0 = performance.now();
  if (m.kind === "vehicles") {
    for (const dir of ["/vehicles", "/studio/vehicles"]) {
      if (!lib.FS.analyzePath(dir).exists) lib.FS.mkdir(dir);
      for (const [name, text] of Object.entries(m.files)) lib.FS.writeFile(dir + "/" + safeName(name), text);
    }
    postMessage({id: m.id, kind: m.kind});
  } else if (m.kind === "file") {
    lib.FS.writeFile("/studio/" + safeName(m.name), m.text);
    postMessage({id: m.id, kind: m.kind, name: safeName(m.name)});
  } else if (m.kind === "profile") {
    lib.FS.writeFile("/studio/" + safeName(m.name), m.text);
    postMessage({id: m.id, kind: m.kind, out: JSON.parse(lib.profile(safeName(m.name)))});
  } else if (m.kind === "run") {
    self.trackrideTokens = m.tokens;
    const out = JSON.parse(lib.run(m.scenario));
    self.trackrideTokens = null;
    if (out.ok && !out.discarded) {  // the files the library wrote, as text
      const read = name => lib.FS.readFile("/studio/run/" + name, {encoding: "utf8"});
      out.summary_json = read("summary.json");
      out.timeseries_csv = read("timeseries.csv");
      out.scene_json = out.scene ? read("scene.json") : null;
    }
    postMessage({id: m.id, kind: m.kind, out, ms: performance.now() - t0});
  } else if (m.kind === "mobility") {
    const text = lib.mobility(safeName(m.vehicle), JSON.stringify(m.options || {}));
    postMessage({id: m.id, kind: m.kind, text, ms: performance.now() - t0});
  } else if (m.kind === "defaults") {
    postMessage({id: m.id, kind: m.kind, text: lib.mobilityDefaults()});
  }
};
