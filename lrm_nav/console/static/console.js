// The dispatch console's page: the live map and state from /ws, requests and the stop through the JSON API.
"use strict";

const lrm = { map: null, state: null, pose: null, token: sessionStorage.getItem("lrm_token") || "",
              latencies: [], updates: 0, poses: 0 };
// What a test or a benchmark reads: each new pose's age when drawn (s, from its /odom stamp), updates received.
lrm.drain = () => { const out = lrm.latencies; lrm.latencies = []; return out; };
window.lrm = lrm;
const $ = (id) => document.getElementById(id);
const canvas = $("map"), ctx = canvas.getContext("2d");

function api(method, path, body) {
  const headers = { "Content-Type": "application/json" };
  if (lrm.token) headers.Authorization = "Bearer " + lrm.token;
  return fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) })
    .then(async (r) => {
      const data = await r.json().catch(() => ({}));
      if (!r.ok) {
        const detail = Array.isArray(data.detail) ? data.detail.map((d) => d.msg).join("; ") : data.detail;
        throw new Error(detail || r.statusText);
      }
      return data;
    });
}

// --- the map -------------------------------------------------------------------------------------------
function view() {
  const [x0, y0, x1, y1] = lrm.map.extent;
  const s = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
  return { s, px: (x) => (x - x0) * s, py: (y) => canvas.height - (y - y0) * s };
}

function poly(v, points, fill, stroke) {
  ctx.beginPath();
  points.forEach(([x, y], i) => (i ? ctx.lineTo(v.px(x), v.py(y)) : ctx.moveTo(v.px(x), v.py(y))));
  ctx.closePath();
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
}

function line(v, points, color, width) {
  if (!points || points.length < 2) return;
  ctx.beginPath();
  points.forEach(([x, y], i) => (i ? ctx.lineTo(v.px(x), v.py(y)) : ctx.moveTo(v.px(x), v.py(y))));
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.stroke(); ctx.lineWidth = 1;
}

function draw() {
  if (!lrm.map) return;
  const v = view(), m = lrm.map, st = lrm.state || {};
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = "#e7e5d8"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  for (const [name, z] of Object.entries(m.zones)) {
    const [cx, cy] = z.center, [w, h] = z.size;
    poly(v, [[cx - w / 2, cy - h / 2], [cx + w / 2, cy - h / 2], [cx + w / 2, cy + h / 2], [cx - w / 2, cy + h / 2]],
         "#d1fae5", "#6ee7b7");
  }
  m.walkways.forEach((p) => poly(v, p, "#cbd5e1"));
  m.keepout.forEach((p) => poly(v, p, "rgba(220,38,38,.25)", "#dc2626"));
  const risk = st.risk;
  if (risk) {
    const r = risk.resolution;
    for (let j = 0; j < risk.height; j++) for (let i = 0; i < risk.width; i++) {
      const c = risk.data[j * risk.width + i];
      if (c <= 5) continue;
      const x = risk.origin[0] + i * r, y = risk.origin[1] + j * r;
      ctx.fillStyle = c < 0 ? "rgba(0,0,0,.06)" : `rgba(220,38,38,${Math.min(0.75, c / 130)})`;
      ctx.fillRect(v.px(x), v.py(y + r), r * v.s + 0.5, r * v.s + 0.5);
    }
  }
  ctx.fillStyle = "#374151";
  m.tents.forEach((t) => t.walls.forEach(([xa, xb, ya, yb]) =>
    ctx.fillRect(v.px(xa), v.py(yb), Math.max(1.5, (xb - xa) * v.s), Math.max(1.5, (yb - ya) * v.s))));
  ctx.font = "13px system-ui"; ctx.fillStyle = "#111";
  m.places.forEach((p) => ctx.fillText(p.label, v.px(p.x) - 22, v.py(p.y) + 4));
  line(v, st.route, "#10b981", 3);
  line(v, st.plan, "#f59e0b", 3);
  ctx.fillStyle = "#7c3aed";
  (st.people || []).forEach(([x, y]) => { ctx.beginPath(); ctx.arc(v.px(x), v.py(y), 3, 0, 7); ctx.fill(); });
  const pose = lrm.pose;
  if (pose) {
    const x = v.px(pose.x), y = v.py(pose.y), a = -pose.yaw, s = Math.max(7, 0.8 * v.s);
    ctx.save(); ctx.translate(x, y); ctx.rotate(a);
    ctx.beginPath(); ctx.moveTo(s, 0); ctx.lineTo(-s * 0.7, s * 0.6); ctx.lineTo(-s * 0.7, -s * 0.6); ctx.closePath();
    ctx.fillStyle = "#2563eb"; ctx.fill(); ctx.restore();
  }
}

// --- the state -----------------------------------------------------------------------------------------
function text(id, value) { const el = $(id); if (el.textContent !== value) el.textContent = value; }

function place(name) {
  const p = lrm.map && lrm.map.places.find((q) => q.name === name);
  return p ? p.label : name;
}

function showState(st) {
  lrm.state = st;
  const safety = st.safety ? st.safety.state : null;
  const silent = st.safety_words.startsWith("no word");
  text("safety", st.safety_words);
  $("safety").className = "safety" + (silent || ["stop", "drop", "estop", "stale", "lost"].includes(safety) ? " bad"
                                      : (safety && safety !== "clear" ? " warn" : ""));
  $("safety").dataset.state = safety || "";
  const mission = st.mission;
  if (mission) {
    const status = mission.status ? ` (${mission.status.state}: ${mission.status.reason})` : "";
    text("active", `#${mission.id} ${place(mission.from)} → ${place(mission.to)}: ${mission.leg}${status}`);
    $("active").dataset.id = mission.id;
    const eta = mission.eta_s;
    text("eta", eta == null ? "-" : (eta < 90 ? `${Math.round(eta)} s` : `about ${Math.round(eta / 60)} min`));
  } else {
    text("active", "No transport under way."); $("active").dataset.id = ""; text("eta", "-");
  }
  const queue = $("queue");
  const items = st.queue.map((t) => `${t.id}|${t.priority}`).join(",");
  if (queue.dataset.items !== items) {
    queue.dataset.items = items;
    queue.replaceChildren(...st.queue.map((t) => {
      const li = document.createElement("li");
      li.dataset.id = t.id;
      li.textContent = `#${t.id} ${place(t.from)} → ${place(t.to)}${t.patient ? " (" + t.patient + ")" : ""}` +
                       (t.priority ? ` priority ${t.priority} ` : " ");
      const cancel = document.createElement("button");
      cancel.textContent = "Cancel"; cancel.disabled = !lrm.token; cancel.onclick = () => cancelTransport(t.id);
      li.append(cancel);
      return li;
    }));
  }
  $("stop").classList.toggle("latched", !!st.estop);
  $("reset").disabled = !(lrm.token && st.estop);
  draw();
}

function refreshHistory() {
  return api("GET", "/api/transports?limit=30").then((rows) => {
    $("history").replaceChildren(...rows.map((t) => {
      const tr = document.createElement("tr");
      tr.dataset.id = t.id; tr.dataset.state = t.state;
      const took = t.started && t.ended ? (t.ended - t.started).toFixed(0) : "";
      [t.id, place(t.from), place(t.to), t.patient, t.state, t.reason, new Date(t.created * 1000).toLocaleTimeString(),
       took, t.contacts, t.safety_stops].forEach((v) => { const td = document.createElement("td"); td.textContent = v; tr.append(td); });
      return tr;
    }));
  }).catch(() => {});
}

function cancelTransport(id) {
  api("DELETE", `/api/transports/${id}`).then(refreshHistory).catch((e) => text("request-msg", e.message));
}

// --- the live link -------------------------------------------------------------------------------------
let socket = null;
function connect() {
  // Signed in, the live state carries the patient references too.
  const query = lrm.token ? "?token=" + encodeURIComponent(lrm.token) : "";
  const ws = socket = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" + query);
  ws.onopen = () => { text("link", "live"); $("link").className = "pill on"; };
  ws.onclose = () => {
    if (ws !== socket) return;  // replaced on purpose (sign in or out)
    text("link", "reconnecting"); $("link").className = "pill off"; setTimeout(connect, 1000);
  };
  ws.onmessage = (event) => {
    const msg = JSON.parse(event.data);
    if (msg.type === "map") {
      lrm.map = msg.map;
      if (!$("from").options.length) {
        for (const id of ["from", "to"]) $(id).replaceChildren(...lrm.map.places.map((p) => new Option(p.label, p.name)));
        $("to").selectedIndex = 1;
      }
      draw();
      return;
    }
    const pose = msg.type === "pose" ? msg.pose : msg.state.pose;
    if (pose && (!lrm.pose || pose.stamp !== lrm.pose.stamp)) {
      lrm.pose = pose; lrm.poses++;
      lrm.latencies.push(Date.now() / 1000 - pose.stamp);
      if (lrm.latencies.length > 1000) lrm.latencies.splice(0, 200);  // bounded: a page left open for days
      text("pose", `${pose.x.toFixed(1)}, ${pose.y.toFixed(1)}`);
    }
    if (msg.type === "state") { lrm.updates++; showState(msg.state); } else { draw(); }
  };
}

// --- staff and requests --------------------------------------------------------------------------------
function showSignedIn() {
  const on = !!lrm.token;
  $("signin-form").hidden = on; $("signed").hidden = !on; $("request").disabled = !on;
  $("queue").dataset.items = "";  // redrawn: its cancel buttons follow the sign-in
  if (lrm.state) showState(lrm.state);
}

function signedInChanged() {
  showSignedIn();
  refreshHistory();
  if (socket) { const old = socket; socket = null; old.close(); }
  connect();
}

$("signin-form").onsubmit = (e) => {
  e.preventDefault();
  lrm.token = $("token").value.trim();
  api("GET", "/api/auth").then(() => {
    sessionStorage.setItem("lrm_token", lrm.token); text("staff-msg", ""); signedInChanged();
  }).catch((err) => { lrm.token = ""; text("staff-msg", err.message); showSignedIn(); });
};
$("signout").onclick = () => { lrm.token = ""; sessionStorage.removeItem("lrm_token"); signedInChanged(); };
$("request-form").onsubmit = (e) => {
  e.preventDefault();
  const body = { from: $("from").value, to: $("to").value, priority: Number($("priority").value),
                 patient: $("patient").value.trim() };
  api("POST", "/api/transports", body).then((r) => { text("request-msg", `transport #${r.id} queued`); refreshHistory(); })
    .catch((err) => text("request-msg", err.message));
};
$("stop").onclick = () => api("POST", "/api/estop").then(() => text("staff-msg", "emergency stop sent"))
  .catch((err) => text("staff-msg", "STOP FAILED: " + err.message));
$("reset").onclick = () => api("POST", "/api/estop/reset").then((r) => text("staff-msg", "reset: " + r.message))
  .catch((err) => text("staff-msg", err.message));

showSignedIn();
connect();
refreshHistory();
setInterval(refreshHistory, 3000);
