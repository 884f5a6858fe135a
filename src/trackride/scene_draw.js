// The animation's drawing of one frame of a scene (scene.hpp documents the
// JSON): road, hull, arms, wheels in their contact colours, sprocket, idler,
// band and the road's normal forces. Shared by the run's viewer
// (viewer.html) and the studio (web/studio.html); CMake inlines it into both.
// Frame k's time and chassis pose, as both viewers caption it.
function sceneFrameCaption(scene, k) {
  const c = scene.frames[k].c;
  return `t = ${scene.t_s[k].toFixed(2)} s  x = ${c[0].toFixed(2)} m  y = ${c[1].toFixed(3)} m  ` +
         `pitch = ${(c[2] * 180 / Math.PI).toFixed(2)} deg`;
}
// Draws frame k of `scene` on the 2-D context `ctx` at `scale` pixels per metre.
function drawSceneFrame(ctx, scene, k, scale) {
  const canvas = ctx.canvas, frames = scene.frames, veh = scene.vehicle;
  function toScreen(x, y, cx, cy) {
    return [canvas.width / 2 + (x - cx) * scale, canvas.height * 0.55 - (y - cy) * scale];
  }
  function circle(p, r, fill, stroke, cx, cy) {
    const [sx, sy] = toScreen(p[0], p[1], cx, cy);
    ctx.beginPath();
    ctx.arc(sx, sy, r * scale, 0, 2 * Math.PI);
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    ctx.strokeStyle = stroke; ctx.lineWidth = 1.5; ctx.stroke();
  }
  function polyline(points, cx, cy) {
    ctx.beginPath();
    points.forEach((p, k) => { const [sx, sy] = toScreen(p[0], p[1], cx, cy); k ? ctx.lineTo(sx, sy) : ctx.moveTo(sx, sy); });
  }

  // The view follows the chassis along x; heights stay put so that the road does not move.
  const f = frames[k], cx = f.c[0], cy = frames[0].c[1], psi = f.c[2];
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  // Road, filled below.
  const road = scene.road.filter(p => Math.abs(p[0] - cx) < canvas.width / scale);
  if (road.length > 1) {
    polyline(road, cx, cy);
    const [ex] = toScreen(road[road.length - 1][0], 0, cx, cy), [bx] = toScreen(road[0][0], 0, cx, cy);
    ctx.lineTo(ex, canvas.height); ctx.lineTo(bx, canvas.height); ctx.closePath();
    ctx.fillStyle = "#ddd"; ctx.fill(); ctx.strokeStyle = "#555"; ctx.lineWidth = 1.5; ctx.stroke();
  }
  // Hull (schematic), posed by the chassis.
  const c = Math.cos(psi), s = Math.sin(psi);
  polyline(veh.hull.concat([veh.hull[0]]).map(p => [cx + c * p[0] - s * p[1], cy + s * p[0] + c * p[1]]), cx, cy);
  ctx.fillStyle = "rgba(70,110,160,0.15)"; ctx.fill(); ctx.strokeStyle = "#468"; ctx.lineWidth = 1.5; ctx.stroke();
  // Arms, wheels, sprocket, idler.
  f.w.forEach((w, i) => {
    polyline([f.p[i], w], cx, cy); ctx.strokeStyle = "#333"; ctx.lineWidth = 3; ctx.stroke();
    circle(w, veh.wheel_radius_m, ["rgba(220,50,50,0.35)", "rgba(40,170,110,0.35)", "rgba(230,150,0,0.35)"][w[2]],
           ["#d33", "#2a7", "#e90"][w[2]], cx, cy);
  });
  circle(f.s, veh.sprocket_radius_m, "rgba(0,0,0,0.1)", "#333", cx, cy);
  circle(f.i, veh.idler_radius_m, "rgba(0,0,0,0.1)", "#333", cx, cy);
  // Band: spans, and each wrap arc from where the band arrives to where it leaves.
  const front = veh.sprocket_at_front;  // the band loop: rear circle, wheels, front circle
  const centres = [front ? f.i : f.s].concat(f.w.map(w => [w[0], w[1]]), [front ? f.s : f.i]);
  const radii = [front ? veh.idler_radius_m : veh.sprocket_radius_m].concat(
      f.w.map(() => veh.wheel_radius_m), [front ? veh.sprocket_radius_m : veh.idler_radius_m]);
  const band = [];
  const K = centres.length;
  for (let j = 0; j < K; ++j) {
    const arrive = f.band[(j + K - 1) % K].slice(2, 4), o = centres[j];
    const a0 = Math.atan2(arrive[1] - o[1], arrive[0] - o[0]);
    for (let t = 0; t <= 12; ++t) {
      const a = a0 + f.wrap[j] * t / 12;
      band.push([o[0] + radii[j] * Math.cos(a), o[1] + radii[j] * Math.sin(a)]);
    }
    band.push(f.band[j].slice(0, 2), f.band[j].slice(2, 4));
  }
  polyline(band.concat([band[0]]), cx, cy); ctx.strokeStyle = "#111"; ctx.lineWidth = 2; ctx.stroke();
  // Normal forces at the contact points, 1 m per 50 kN.
  f.w.forEach(w => {
    if (w[3] <= 0) return;
    const g = [w[0] - veh.wheel_radius_m * w[4], w[1] - veh.wheel_radius_m * w[5]];
    const len = w[3] / 5e4, tip = [g[0] + len * w[4], g[1] + len * w[5]];
    polyline([g, tip], cx, cy); ctx.strokeStyle = "#06c"; ctx.lineWidth = 2.5; ctx.stroke();
    const [tx, ty] = toScreen(tip[0], tip[1], cx, cy);
    ctx.beginPath(); ctx.arc(tx, ty, 3.5, 0, 2 * Math.PI); ctx.fillStyle = "#06c"; ctx.fill();
  });
}
