// Labyrinth's web view: the map of a search, live (Server-Sent Events) or replayed (a timeline
// from the server, or embedded in a self-contained export). No library, no network but its own.
"use strict";

const COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
const SVG = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const L = { updates: 0, history: [], seeded: false, state: null, mode: null, timeline: null, lastStatus: null, following: true, live: null, notes: [] };
window.labyrinth = L; // what the page shows, for people in a console and for the browser tests

let frame = null; // {minx, maxy, pad}: local metres to SVG units
const colour = {};

function esc(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}
function fmt(v, digits = 1, unit = "") {
  return v === null || v === undefined ? "-" : `${Number(v).toFixed(digits)}${unit}`;
}
function X(x) { return (x - frame.minx + frame.pad).toFixed(3); }
function Y(y) { return (frame.maxy - y + frame.pad).toFixed(3); }
function ringPath(ring) {
  return ring.length ? "M" + ring.map((p) => `${X(p[0])} ${Y(p[1])}`).join("L") + "Z" : "";
}
function polygonPath(poly) { return ringPath(poly.outer) + (poly.holes || []).map(ringPath).join(""); }

function setFloor(floor) {
  const xs = floor.outer.map((p) => p[0]), ys = floor.outer.map((p) => p[1]);
  const minx = Math.min(...xs), maxx = Math.max(...xs), miny = Math.min(...ys), maxy = Math.max(...ys);
  const pad = 0.04 * Math.max(maxx - minx, maxy - miny, 1);
  frame = { floor, minx, maxy, pad, w: maxx - minx + 2 * pad, h: maxy - miny + 2 * pad, size: Math.max(maxx - minx, maxy - miny) };
  const map = $("map");
  map.setAttribute("viewBox", `0 0 ${frame.w.toFixed(3)} ${frame.h.toFixed(3)}`);
  $("floor").innerHTML = `<path d="${polygonPath(floor)}" fill="#f4f1ea" fill-rule="evenodd" stroke="#333" stroke-width="${(frame.size / 300).toFixed(3)}"/>`;
}

function inRing(ring, x, y) {
  let inside = false;
  for (let i = 0, j = ring.length - 1; i < ring.length; j = i++) {
    const [xi, yi] = ring[i], [xj, yj] = ring[j];
    if (yi > y !== yj > y && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}
function free(x, y) {
  const f = frame.floor;
  return inRing(f.outer, x, y) && !(f.holes || []).some((h) => inRing(h, x, y));
}

function crosses(b, [x0, y0], [x1, y1]) {
  // whether the segment (x0, y0)-(x1, y1) meets box b (clipped to it, Liang-Barsky)
  let t0 = 0, t1 = 1;
  const dx = x1 - x0, dy = y1 - y0;
  for (const [p, q] of [[-dx, x0 - b.x0], [dx, b.x1 - x0], [-dy, y0 - b.y0], [dy, b.y1 - y0]]) {
    if (p === 0) { if (q < 0) return false; continue; }
    const r = q / p;
    if (p < 0) t0 = Math.max(t0, r); else t1 = Math.min(t1, r);
    if (t0 > t1) return false;
  }
  return true;
}

function labelPlace(x, y, w, h, u, taken, segments) {
  // where a drone's label goes, in metres: of four corners around it, the first whose box lies on
  // the free floor (not over a rack or a wall), clear of the labels placed and of the routes
  const corners = [[1.5 * u, 1.2 * u], [-1.5 * u - w, 1.2 * u], [1.5 * u, -1.2 * u - h], [-1.5 * u - w, -1.2 * u - h]];
  const boxes = corners.map(([dx, dy]) => ({ x0: x + dx, y0: y + dy, x1: x + dx + w, y1: y + dy + h }));
  const cost = (b) =>
    4 * ![[b.x0, b.y0], [b.x1, b.y0], [b.x0, b.y1], [b.x1, b.y1], [(b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2]].every(([px, py]) => free(px, py)) +
    2 * taken.some((t) => b.x0 < t.x1 && t.x0 < b.x1 && b.y0 < t.y1 && t.y0 < b.y1) +
    segments.some(([a, c]) => crosses(b, a, c));
  const costs = boxes.map(cost);
  const box = boxes[costs.indexOf(Math.min(...costs))];
  taken.push(box);
  return box;
}

function droneColour(id) {
  if (!(id in colour)) colour[id] = COLOURS[Object.keys(colour).length % COLOURS.length];
  return colour[id];
}

function draw(st) {
  L.state = st;
  if (!frame) setFloor(st.floor);
  const u = frame.size / 100; // one "unit" of marks, in metres
  $("contaminated").innerHTML = st.contaminated.regions
    .map((r) => `<path d="${polygonPath(r)}" fill="#d62728" fill-opacity="0.45" fill-rule="evenodd" stroke="#d62728" stroke-width="${(u / 8).toFixed(3)}"/>`)
    .join("");
  const posts = st.posts.map((p) => Object.assign({ name: postName(p) }, p));
  $("portals").innerHTML = (st.portals || [])
    .map((p) => `<path class="portal" data-portal="${esc(p.id)}" d="${polygonPath(p.landing)}" fill="#9467bd" fill-opacity="0.3" fill-rule="evenodd" stroke="#9467bd" stroke-width="${(u / 5).toFixed(3)}"><title>${esc(portalName(p))}</title></path>`)
    .join("");
  $("portal-key").hidden = !(st.portals || []).length;
  $("views").innerHTML = posts.filter((p) => p.held)
    .map((p) => `<path class="view" data-drone="${esc(p.drone)}" d="${polygonPath(p.view)}" fill="#3182bd" fill-opacity="0.18" fill-rule="evenodd" stroke="#3182bd" stroke-dasharray="${u} ${u / 2}" stroke-width="${(u / 6).toFixed(3)}"><title>view held by ${esc(p.drone)} at its ${esc(p.name)}</title></path>`)
    .join("");
  $("routes").innerHTML = st.routes.map((r) => {
    const c = droneColour(r.drone);
    const pts = r.waypoints.map((p) => `${X(p[0])},${Y(p[1])}`).join(" ");
    const transit = r.transit.length ? `<polyline points="${r.transit.map((p) => `${X(p[0])},${Y(p[1])}`).join(" ")}" fill="none" stroke="${c}" stroke-dasharray="${u} ${u}" stroke-width="${(u / 4).toFixed(3)}"/>` : "";
    const dots = r.waypoints.map((p, k) => `<circle cx="${X(p[0])}" cy="${Y(p[1])}" r="${(u / 2.5).toFixed(3)}" fill="${r.reached.includes(k) ? c : "#fff"}" stroke="${c}" stroke-width="${(u / 8).toFixed(3)}"/>`).join("");
    return `<g class="route" data-drone="${esc(r.drone)}"><polyline points="${pts}" fill="none" stroke="${c}" stroke-opacity="0.55" stroke-width="${(u / 3).toFixed(3)}"/>${transit}${dots}</g>`;
  }).join("");
  $("posts").innerHTML = posts.map((p) => `<circle class="post" data-drone="${esc(p.drone)}" cx="${X(p.x_m)}" cy="${Y(p.y_m)}" r="${(1.6 * u).toFixed(3)}" fill="none" stroke="${p.held ? "#3182bd" : "#333"}" stroke-width="${(u / 3).toFixed(3)}"><title>${esc(p.drone)}'s ${esc(p.name)}${p.held ? ", held now" : ""}</title></circle>`).join("");
  const taken = [];
  const segments = st.routes.flatMap((r) => [r.waypoints, r.transit].flatMap((line) => line.slice(1).map((p, k) => [line[k], p])));
  $("drones").innerHTML = st.drones.filter((d) => d.x_m !== null).map((d) => {
    const c = droneColour(d.id), x = X(d.x_m), y = Y(d.y_m), r = (1.1 * u).toFixed(3);
    const label = `${d.id} ${d.role}`, size = 2.2 * u;
    const at = labelPlace(d.x_m, d.y_m, 0.6 * size * label.length, size, u, taken, segments);
    const fill = d.role === "spare" || d.role === "idle" ? "#fff" : c;
    const mark = d.role === "stuck" ? `<path d="M${x - r} ${y - r}L${+x + +r} ${+y + +r}M${x - r} ${+y + +r}L${+x + +r} ${y - r}" stroke="#000" stroke-width="${(u / 3).toFixed(3)}"/>` : "";
    return `<g class="drone" data-id="${esc(d.id)}" data-role="${esc(d.role)}" data-x="${d.x_m}" data-y="${d.y_m}"><circle cx="${x}" cy="${y}" r="${r}" fill="${fill}" stroke="${c}" stroke-width="${(u / 2.5).toFixed(3)}"/>${mark}<text class="label" x="${X(at.x0)}" y="${(+Y(at.y0) - 0.2 * size).toFixed(3)}" font-size="${size.toFixed(3)}" fill="#111" stroke="#fff" stroke-width="${(u / 2).toFixed(3)}" paint-order="stroke">${esc(label)}</text></g>`;
  }).join("");
  drawPanel(st);
}

function postName(p) {
  // "guard post at waypoint 3, waits there for d1 at waypoint 5"
  const waits = p.wait_for.map((w) => w.replace("#", " at waypoint "));
  return `guard post at waypoint ${p.waypoint}, ` + (waits.length ? `waits there for ${waits.join(", ")}` : "held for the whole search");
}

function portalName(p) {
  // "stairs-0-1 (stairs): its landing here, held by L0d3 until the whole building is searched"
  const by = p.held_by.length ? `held by ${p.held_by.join(", ")} until the whole building is searched` : "held by no guard";
  return `${p.id} (${p.category}): its landing here, ${by}`;
}

function drawPanel(st) {
  const phase = $("phase");
  phase.textContent = st.phase;
  phase.className = "badge " + st.phase;
  $("clock").textContent = fmt(st.t_s, 1, " s");
  const waiting = $("waiting");
  waiting.hidden = !st.waiting;
  waiting.textContent = st.waiting || "";
  $("search").textContent = fmt(st.search_s, 1, " s");
  const area = $("area");
  area.textContent = `${fmt(st.contaminated.area_m2, 1)} m²`;
  area.dataset.areaM2 = st.contaminated.area_m2;
  const c = st.contaminated;
  const cleared = $("cleared");
  cleared.className = st.cleared ? "ok" : c.problem ? "bad" : "";
  cleared.textContent = st.cleared ? "CLEARED" : c.problem ? `cannot check: ${c.problem}` : c.cut_s !== null && c.cut_s !== undefined ? `as at ${fmt(c.cut_s, 1)} s, when a drone was last heard` : "";
  const live = L.mode === "live" && L.following;
  $("drones-table").querySelector("tbody").innerHTML = st.drones.map((d) => `<tr data-id="${esc(d.id)}">
    <td style="color:${droneColour(d.id)}">${esc(d.id)}</td><td class="role-${esc(d.role)}">${esc(d.role)}</td>
    <td${d.waits_for ? ' class="waits"' : ""}>${d.waits_for ? (d.waits_for.length ? "waits for " + esc(d.waits_for.join(", ")) : "ready") : esc(d.mode ?? "-")}${d.lost ? " (LOST)" : ""}</td><td>${fmt(d.battery_pct, 0, "%")}</td><td>${d.link_age_s !== null && !live ? "≤ " : ""}${fmt(d.link_age_s, 1, " s")}</td>
    <td>${d.x_m === null ? "-" : `${fmt(d.x_m)}, ${fmt(d.y_m)} @ ${fmt(d.alt_m)} m`}</td><td>${d.reached}/${d.waypoints}</td>
    <td>${live && d.holding ? `<button data-command="release ${esc(d.id)}" title="waits for ${esc(d.holding.join(", "))}">release</button>` : ""}</td></tr>`).join("");
  if (live || L.mode === "ended" || L.mode === "replay") {
    const last = L.history[L.history.length - 1];
    if (!last || last[0] !== st.t_s) L.history.push([st.t_s, st.contaminated.area_m2]);
  }
  drawChart();
}

function drawChart() {
  // area (m²) over journal time (s): the plot in [X0, 296] x [4, Y0] of a 300 x 100 box, labelled axes
  const h = L.history.filter((p) => p[0] !== null);
  if (h.length < 2) return;
  const X0 = 40, Y0 = 80, t0 = Math.min(0, h[0][0]), t1 = Math.max(h[h.length - 1][0], t0 + 1);
  const amax = Math.max(...h.map((p) => p[1]), 1e-9);
  const px = (t) => (X0 + ((296 - X0) * (t - t0)) / (t1 - t0)).toFixed(1);
  const py = (a) => (Y0 - ((Y0 - 4) * a) / amax).toFixed(1);
  const pts = h.map((p) => `${px(p[0])},${py(p[1])}`).join(" ");
  const text = (x, y, anchor, s) => `<text x="${x}" y="${y}" text-anchor="${anchor}" font-size="9" fill="#555">${esc(s)}</text>`;
  $("chart").innerHTML = `<path d="M${X0} 4V${Y0}H296" fill="none" stroke="#999" stroke-width="0.8"/>` +
    text(X0 - 3, 10, "end", `${amax.toFixed(0)} m²`) + text(X0 - 3, Y0, "end", "0 m²") +
    text(X0, Y0 + 11, "start", `${t0.toFixed(0)} s`) + text(296, Y0 + 11, "end", `${t1.toFixed(1)} s`) +
    text((X0 + 296) / 2, Y0 + 11, "middle", "time since the run's start") +
    `<polyline points="${pts}" fill="none" stroke="#d62728" stroke-width="1.5"/>`;
}

function addEvent(ev) {
  const li = document.createElement("li");
  li.className = ev.kind;
  li.textContent = `${fmt(ev.t_s, 1, " s")}  ${ev.drone ? ev.drone + ": " : ""}${ev.what}${ev.detail ? ": " + ev.detail : ""}`;
  const list = $("events");
  list.insertBefore(li, list.firstChild);
  while (list.children.length > 300) list.removeChild(list.lastChild);
}

// --- live -------------------------------------------------------------------------------------

function startLive() {
  L.mode = "live";
  const hash = new URLSearchParams(location.hash.slice(1));
  if (hash.get("token")) $("token").value = hash.get("token");
  document.body.addEventListener("click", (e) => {
    const cmd = e.target.closest("button[data-command]");
    if (cmd) command(cmd.dataset.command);
  });
  L.timeline = { frames: [], shared: { regions: {}, routes: {}, posts: {} }, events: [], finished: false, frame_s: 0.5 };
  $("replay").hidden = false;
  $("live").hidden = false;
  $("live").onclick = goLive;
  $("play").onclick = () => (playing ? stop() : play());
  $("slider").oninput = () => { stop(); scrub(+$("slider").value); };
  const source = new EventSource("api/events");
  source.addEventListener("state", (e) => {
    L.updates += 1;
    const st = JSON.parse(e.data);
    L.live = st;
    if (L.following) draw(st);
    showLink();
    if (st.finished && L.mode === "live") {
      source.close();
      L.mode = "ended";
      L.following = true;
      $("live").hidden = true;
      document.body.classList.remove("scrubbed");
      document.body.classList.add("replay");
      loadTimeline();
    }
  });
  source.addEventListener("note", (e) => {
    const ev = JSON.parse(e.data);
    L.notes.push(ev);
    if (L.notes.length > 300) L.notes.shift();
    if (L.following) addEvent(ev);
  });
  source.addEventListener("frames", () => growLive());
  growLive();
  source.addEventListener("error", () => { $("link").textContent = "no connection to the run"; });
}

function showLink() {
  const tl = L.timeline, at = L.state ? L.state.t_s : null;
  $("link").textContent = L.following ? "live" : `at ${fmt(at, 1)} s of ${fmt(L.live ? L.live.t_s : null, 1)} s: not live`;
  $("live").textContent = L.following ? "● live" : "go live";
  $("live").className = L.following ? "on" : "";
  if (L.following && tl.frames.length) {
    $("slider").value = tl.frames.length - 1;
    $("replay-time").textContent = `live, ${fmt(L.live ? L.live.t_s : null, 1)} s`;
  }
}

let growing = null;

async function growLive() {
  // the frames the run gained since the last fetch, their shared parts keyed apart from earlier ones
  if (growing) { growing.again = true; return; }
  growing = { again: false };
  try {
    const tl = L.timeline;
    const part = await (await fetch(`api/timeline?since=${tl.frames.length}`)).json();
    if (part.since === tl.frames.length) {
      for (const [kind, values] of Object.entries(part.shared))
        for (const [k, v] of Object.entries(values)) tl.shared[kind][`${part.since}.${k}`] = v;
      for (const f of part.frames) {
        f.routes = `${part.since}.${f.routes}`;
        f.posts = `${part.since}.${f.posts}`;
        f.contaminated.regions = `${part.since}.${f.contaminated.regions}`;
        tl.frames.push(f);
      }
      Object.assign(tl, { events: part.events, floor: part.floor, portals: part.portals, frame_s: part.frame_s });
      $("slider").max = Math.max(0, tl.frames.length - 1);
      if (L.following) {
        // the chart from the journal's start (not from when the page was opened), then live
        const early = tl.frames.map((fr) => [fr.t_s, fr.contaminated.area_m2]);
        const last = early.length ? early[early.length - 1][0] : -Infinity;
        L.history = early.concat(L.history.filter((p) => p[0] !== null && p[0] > last));
        L.seeded = true;
        drawChart();
        showLink();
      }
    }
  } finally {
    const again = growing.again;
    growing = null;
    if (again) growLive();
  }
}

function scrub(i) {
  // a live run shown as it was at frame i; new frames and states keep arriving meanwhile
  if (L.following) document.body.classList.add("scrubbed");
  L.following = false;
  showFrame(i);
  showLink();
}

function goLive() {
  stop();
  L.following = true;
  document.body.classList.remove("scrubbed");
  const tl = L.timeline;
  L.history = tl.frames.map((f) => [f.t_s, f.contaminated.area_m2]);
  if (L.live) draw(L.live);
  const list = $("events");
  list.innerHTML = "";
  L.notes.forEach(addEvent);
  showLink();
}

async function command(text) {
  const status = $("status");
  status.textContent = `${text}: sending`;
  try {
    const resp = await fetch("api/command", {
      method: "POST",
      headers: { "Content-Type": "application/json", "X-Labyrinth-Token": $("token").value.trim() },
      body: JSON.stringify({ command: text }),
    });
    const body = await resp.json();
    L.lastStatus = { command: text, status: resp.status, body };
    status.className = resp.ok ? "ok" : "bad";
    status.textContent = resp.ok ? `${text}: accepted` : `${text}: refused (${resp.status}): ${body.error}`;
  } catch (err) {
    L.lastStatus = { command: text, status: 0, body: { error: String(err) } };
    status.className = "bad";
    status.textContent = `${text}: ${err}`;
  }
}

// --- replay -----------------------------------------------------------------------------------

function expand(tl, f) {
  const st = Object.assign({}, f, { floor: tl.floor, portals: tl.portals || [], routes: tl.shared.routes[f.routes], posts: tl.shared.posts[f.posts] });
  st.contaminated = Object.assign({}, f.contaminated, { regions: tl.shared.regions[f.contaminated.regions] });
  return st;
}

let playing = null;

function showFrame(i) {
  const tl = L.timeline;
  if (!tl || !tl.frames.length) return;
  i = Math.max(0, Math.min(i, tl.frames.length - 1));
  $("slider").value = i;
  const st = expand(tl, tl.frames[i]);
  L.history = tl.frames.slice(0, i + 1).map((f) => [f.t_s, f.contaminated.area_m2]);
  draw(st);
  $("replay-time").textContent = `${fmt(st.t_s, 1)} / ${fmt(tl.frames[tl.frames.length - 1].t_s, 1)} s`;
  const list = $("events");
  list.innerHTML = "";
  tl.events.slice(0, st.events).slice(-300).forEach(addEvent);
}

function startReplay(tl, fromServer) {
  L.mode = fromServer === null ? "export" : L.mode === "ended" ? "ended" : "replay";
  document.body.classList.add("replay");
  L.timeline = tl;
  frame = null;
  setFloor(tl.floor);
  $("replay").hidden = false;
  const slider = $("slider");
  slider.max = Math.max(0, tl.frames.length - 1);
  slider.oninput = () => { stop(); showFrame(+slider.value); };
  $("play").onclick = () => (playing ? stop() : play());
  showFrame(tl.frames.length - 1); // the end, drones drawn; Play starts from the beginning
  $("link").textContent = fromServer === null ? "replay (exported)" : "replay";
}

function play() {
  const tl = L.timeline, slider = $("slider");
  if (+slider.value >= tl.frames.length - 1) slider.value = 0;
  if (L.mode === "live") scrub(+slider.value);
  $("play").textContent = "Pause";
  const tick = () => {
    const i = +slider.value + 1;
    if (i >= tl.frames.length) { if (L.mode === "live") goLive(); else if (tl.finished) stop(); return; }
    if (L.mode === "live") scrub(i); else showFrame(i);
  };
  playing = setInterval(tick, (1000 * tl.frame_s) / +$("speed").value);
  $("speed").onchange = () => { if (playing) { stop(); play(); } };
}

function stop() {
  if (playing) clearInterval(playing);
  playing = null;
  $("play").textContent = "Play";
}

async function loadTimeline() {
  const resp = await fetch("api/timeline");
  const tl = await resp.json();
  startReplay(tl, true);
  if (!tl.finished) setTimeout(() => growTimeline(), 1000);
}

async function growTimeline() {
  // a replay of a search still being flown: fetch the whole timeline again as it grows
  const resp = await fetch("api/timeline");
  const tl = await resp.json();
  const at = +$("slider").value, follow = at >= L.timeline.frames.length - 1;
  L.timeline = tl;
  $("slider").max = Math.max(0, tl.frames.length - 1);
  if (!playing) showFrame(follow ? tl.frames.length - 1 : at);
  if (!tl.finished) setTimeout(growTimeline, 1000);
}

function offline(files) {
  // an exported replay: its download links give the journal and the plan embedded in it
  for (const [id, text, type] of [["get-journal", files.journal, "application/x-ndjson"], ["get-plan", files.plan, "application/json"]]) {
    const a = $(id);
    if (text === null) a.hidden = true;
    else a.href = URL.createObjectURL(new Blob([text], { type }));
  }
}

function boot() {
  const embedded = $("timeline-data");
  if (embedded) {
    offline(JSON.parse($("files-data").textContent));
    startReplay(JSON.parse(embedded.textContent), null);
    return;
  }
  $("get-journal").setAttribute("href", "api/journal"); // served: the server's downloads
  $("get-plan").setAttribute("href", "api/plan");
  fetch("api/state")
    .then((r) => r.json())
    .then((st) => (st.mode === "live" ? startLive() : loadTimeline()))
    .catch((err) => { $("link").textContent = `cannot reach the server: ${err}`; });
}

boot();
