// The twin's HMI: trends (uPlot), latest values, set points and commands over the
// twin's one write path. Values arrive by websocket at 10–20 Hz.
"use strict";
const WINDOW_S = 10;  // seconds of trend shown
const $ = (id) => document.getElementById(id);
const series = (label, stroke) => ({ label, stroke, width: 1.5 });

function chart(id, title, ylabel, lines) {
  const el = $(id);
  const opts = {
    title, width: el.clientWidth || 480, height: 220,
    scales: { x: { time: false } },
    axes: [{ label: "t (s)" }, { label: ylabel }],
    series: [{ label: "t" }, ...lines],
  };
  return { plot: new uPlot(opts, [[], ...lines.map(() => [])], el), data: [[], ...lines.map(() => [])] };
}

const charts = {
  delta: chart("chart-delta", "Penetration δ", "µm", [series("δ", "#1f77b4")]),
  force: chart("chart-force", "Nip force", "N", [series("F_nip", "#d62728"), series("F_set", "#555")]),
  motor: chart("chart-motor", "Motor forces", "N", [series("F_mot", "#2ca02c"), series("F_d", "#9467bd")]),
  position: chart("chart-position", "Contact-roll displacement", "mm", [series("x_cw", "#ff7f0e")]),
};

function append(c, t, columns) {
  c.data[0].push(...t);
  columns.forEach((col, i) => c.data[i + 1].push(...col));
  const end = c.data[0].length ? c.data[0][c.data[0].length - 1] : 0;
  let cut = 0;
  while (cut < c.data[0].length && c.data[0][cut] < end - WINDOW_S) cut++;
  if (cut) c.data.forEach((a) => a.splice(0, cut));
  c.plot.setData(c.data);
}

const fmt = (x, digits) => (x === null || x === undefined ? "—" : Number(x).toFixed(digits));

function show(m) {
  const v = m.values;
  $("state").textContent = m.state;
  $("state").className = "state " + m.state;
  $("fault").textContent = m.fault === "none" ? "" : `fault ${m.fault} (reaction ${m.reaction})`;
  for (const [node, rate] of Object.entries(m.ramps)) {
    $("r-" + node).textContent = rate === null ? "step" : fmt(rate, 0);
  }
  list("alarms", m.alarms);
  $("v-t").textContent = fmt(v.t, 3);
  $("v-f_nip").textContent = fmt(v.f_nip, 0);
  $("v-f_set_ramped").textContent = fmt(v.f_set_ramped, 0);
  $("v-delta").textContent = fmt(v.delta * 1e6, 2);
  $("v-motor").textContent = m.motor_forces.map((f) => fmt(f, 0)).join(" / ");
  $("v-damping_constant").textContent = fmt(v.damping_constant, 0);
  $("v-damping_enabled").textContent = v.damping_enabled ? "on" : "off";
  $("v-diameter").textContent = fmt(m.diameter, 4);
  $("v-progress").textContent = m.progress === null ? "—" : fmt(100 * m.progress, 1) + " %";
  $("progress").value = m.progress === null ? 0 : m.progress;
  $("v-missed").textContent = m.pacing.missed_deadlines ?? "—";
  if (document.activeElement !== $("in-enabled")) $("in-enabled").checked = !!v.damping_enabled;
  const t = m.trend.t;
  if (t.length) {
    append(charts.delta, t, [m.trend.delta.map((x) => x * 1e6)]);
    append(charts.force, t, [m.trend.f_nip, m.trend.f_set]);
    append(charts.motor, t, [m.trend.f_mot, m.trend.f_d]);
    append(charts.position, t, [m.trend.x_cw.map((x) => x * 1e3)]);
  }
  list("events", m.events.slice().reverse().map((e) => e.message));
}

function list(id, lines) {
  $(id).innerHTML = "";
  for (const text of lines) {
    const li = document.createElement("li");
    li.textContent = text;
    $(id).appendChild(li);
  }
}

function say(text, good) {
  $("message").textContent = text;
  $("message").className = "message " + (good ? "good" : "bad");
}

async function post(path, body) {
  const r = await fetch(path, {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  });
  const j = await r.json();
  say(j.status === "Good" ? `${body.node || body.name}: done` : `${j.status}: ${j.message || j.error}`,
      j.status === "Good");
  return j;
}

function number(input) {
  const x = Number(input.value);
  return input.value.trim() === "" ? null : x;
}

$("form-force").addEventListener("submit", (e) => {
  e.preventDefault();
  post("/api/write", { node: "NipForce.SetValue", value: number($("in-force")) });
});
$("form-damping").addEventListener("submit", (e) => {
  e.preventDefault();
  post("/api/write", { node: "DampingConstant.SetValue", value: number($("in-damping")) });
});
$("form-ramp").addEventListener("submit", (e) => {
  e.preventDefault();
  post("/api/write", { node: $("in-ramp-node").value, value: number($("in-ramp")) });
});
$("in-enabled").addEventListener("change", (e) => {
  post("/api/write", { node: "DampingEnabled", value: e.target.checked });
});
document.querySelectorAll("[data-command]").forEach((b) =>
  b.addEventListener("click", () => post("/api/command", { name: b.dataset.command })));
$("logout").addEventListener("click", async () => {
  await fetch("/api/logout", { method: "POST" });
  location.reload();
});

(async function start() {
  const me = await (await fetch("/api/me")).json();
  $("who").textContent = `${me.user} (${me.role})`;
  if (me.role !== "operator") document.querySelectorAll("aside form button, aside input, aside select, .commands button")
    .forEach((el) => { el.disabled = true; });
  let ws;
  const connect = () => {
    ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
    ws.onmessage = (e) => show(JSON.parse(e.data));
    ws.onclose = () => setTimeout(connect, 1000);
  };
  connect();
})();
