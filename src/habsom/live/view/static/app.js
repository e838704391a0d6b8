// habsom's browser view: novelty over time (or distance) with the threshold, the current scan
// as a polar plot at its measured bearings over its field of view, the map's efficacy (a SOM's grid as a heat map, a GWR's graph in 2-D).
// Frames arrive over the WebSocket /ws; window.habsom holds what the page shows (for tests).
"use strict";
const view = { header: null, frames: [], shown: -1, ended: false };
window.habsom = view;

function xOf(f) { return (view.header && view.header.x === "distance" && f.d !== null) ? f.d : f.t; }

function setup(h) {
  view.header = h;
  view.maxRange = h.max_range || 4;
  const xlabel = h.x === "distance" ? "distance travelled (m)" : "time (s)";
  Plotly.newPlot("novelty", [
    { x: [], y: [], mode: "lines", name: "novelty", line: { color: "#1f77b4" } },
    { x: [], y: [], mode: "markers", name: "novel", marker: { color: "#d62728", size: 6 } },
    { x: [], y: [], mode: "markers", name: "now", marker: { color: "#000", size: 10, symbol: "x" }, showlegend: false },
  ], {
    margin: { t: 30, r: 10, b: 45, l: 50 }, title: { text: "novelty", font: { size: 14 } },
    xaxis: { title: { text: xlabel } }, yaxis: { title: { text: "novelty" }, rangemode: "tozero" },
    shapes: [{ type: "line", xref: "paper", x0: 0, x1: 1, y0: h.threshold, y1: h.threshold,
               line: { color: "#d62728", dash: "dash", width: 1 } }],
    annotations: [{ xref: "paper", x: 1, y: h.threshold, text: "threshold " + h.threshold, showarrow: false,
                    xanchor: "right", yanchor: "bottom", font: { color: "#d62728", size: 11 } }],
  }, { responsive: true });
  Plotly.newPlot("scan", [
    { type: "scatterpolar", theta: [], r: [], mode: "markers+lines", fill: "toself",
      marker: { size: 5 }, name: "scan" },
    { type: "scatterpolar", theta: [], r: [], mode: "lines", fill: "toself", hoverinfo: "skip",
      fillcolor: "rgba(44,160,44,0.08)", line: { color: "#2ca02c", width: 1, dash: "dot" },
      name: "field of view" },
  ], {
    margin: { t: 40, r: 30, b: 30, l: 30 }, title: { text: "scan (m)", font: { size: 14 } },
    polar: { angularaxis: { rotation: 90, direction: "counterclockwise",  // 0° ahead, + to the left
                            tickvals: [0, 45, 90, 135, 180, 225, 270, 315],
                            ticktext: ["0°", "45°", "90°", "135°", "180°", "-135°", "-90°", "-45°"] },
             radialaxis: { range: [0, h.max_range || 4] } }, showlegend: false,
  }, { responsive: true });
}

// The field of view as a wedge from the robot out to the plot's range (a disc for a ring).
function wedge(fov, top) {
  const [lo, hi] = fov, full = hi - lo >= 359.5, theta = [], r = [];
  const n = Math.max(2, Math.ceil((hi - lo) / 2));
  for (let i = 0; i <= n; i++) { theta.push(lo + (hi - lo) * i / n); r.push(top); }
  return full ? { theta, r } : { theta: [lo, ...theta, hi], r: [0, ...r, 0] };
}

// What the scan's title says: the field of view measured, or that the bearings are unknown.
function scanTitle(s) {
  if (s.bearings !== "measured") return "scan (m): bearings unknown, drawn as an even ring";
  const span = s.fov[1] - s.fov[0];
  return span >= 359.5 ? "scan (m): a full ring, bearings measured"
    : `scan (m): ${span.toFixed(0)}° field of view (${s.fov[0].toFixed(0)}° to ${s.fov[1].toFixed(0)}°), measured`;
}

function showScan(s) {
  const top = Math.max(view.maxRange || 0, ...s.r.filter((v) => v !== null));
  if (top > (view.maxRange || 0)) { view.maxRange = top; Plotly.relayout("scan", { "polar.radialaxis.range": [0, top] }); }
  const partial = s.fov && s.fov[1] - s.fov[0] < 359.5;
  // a partial scan is closed through the robot, not across the blind side behind it
  const theta = partial ? [s.fov[0], ...s.theta, s.fov[1]] : s.theta;
  const r = partial ? [0, ...s.r, 0] : s.r;
  Plotly.restyle("scan", { theta: [theta], r: [r] }, [0]);
  const title = scanTitle(s);
  const key = `${s.bearings} ${s.fov} ${view.maxRange}`;
  if (s.fov && view.wedgeKey !== key) {  // no wedge where the bearings are not known
    view.wedgeKey = key;
    const w = s.bearings === "measured" ? wedge(s.fov, view.maxRange) : { theta: [], r: [] };
    Plotly.restyle("scan", { theta: [w.theta], r: [w.r] }, [1]);
  }
  if (view.scanTitle !== title) { view.scanTitle = title; Plotly.relayout("scan", { "title.text": title }); }
}

function setupMap(kind) {
  view.mapKind = kind;
  if (kind === "gwr") {
    Plotly.newPlot("map", [
      { x: [], y: [], mode: "lines", line: { color: "#999", width: 1 }, hoverinfo: "skip", name: "edges" },
      { x: [], y: [], mode: "markers", name: "nodes",
        marker: { color: [], cmin: 0, cmax: 1, colorscale: "Viridis", size: 11, colorbar: { title: { text: "efficacy" } },
                  line: { color: "#000", width: 0.5 } } },
    ], { margin: { t: 40, r: 10, b: 40, l: 40 }, title: { text: "GWR nodes (PCA), efficacy", font: { size: 14 } },
         showlegend: false }, { responsive: true });
  } else {
    Plotly.newPlot("map", [{ type: "heatmap", z: [[]], zmin: 0, zmax: 1, colorscale: "Viridis",
                             colorbar: { title: { text: "efficacy" } } },
                           { x: [], y: [], mode: "markers", marker: { color: "#d62728", size: 14, symbol: "x" },
                             name: "winner", showlegend: false }], {
      margin: { t: 40, r: 10, b: 40, l: 40 }, title: { text: "map efficacy (winner: x)", font: { size: 14 } },
      yaxis: { autorange: "reversed", title: { text: "row" } }, xaxis: { title: { text: "column" } },
    }, { responsive: true });
  }
}

function showMap(f) {
  if (!f.map) return;
  if (view.mapKind !== f.map.kind) setupMap(f.map.kind);
  if (f.map.kind === "som") {
    const cols = f.map.z[0].length;
    Plotly.restyle("map", { z: [f.map.z] }, [0]);
    Plotly.restyle("map", { x: [[f.winner % cols]], y: [[Math.floor(f.winner / cols)]] }, [1]);
  } else {
    const ex = [], ey = [];
    for (const [a, b] of f.map.edges) { ex.push(f.map.x[a], f.map.x[b], null); ey.push(f.map.y[a], f.map.y[b], null); }
    Plotly.restyle("map", { x: [ex], y: [ey] }, [0]);
    Plotly.restyle("map", { x: [f.map.x], y: [f.map.y], "marker.color": [f.map.c] }, [1]);
  }
}

function showFrame(k) {
  const f = view.frames[k];
  if (!f) return;
  view.shown = k;
  if (f.scan) showScan(f.scan);
  showMap(f);
  Plotly.restyle("novelty", { x: [[xOf(f)]], y: [[f.novelty]] }, [2]);
  document.getElementById("slider-label").textContent =
    `${k + 1} of ${view.frames.length}: t = ${f.t.toFixed(2)} s, novelty ${f.novelty.toFixed(3)}, winner ${f.winner}`;
}

// Frames are drawn once per animation frame, however many came in between (a backlog).
const pending = [];
let drawing = false;
function addFrame(f) {
  pending.push(f);
  if (!drawing) { drawing = true; requestAnimationFrame(flush); }
}

function flush() {
  drawing = false;
  if (!view.header || pending.length === 0) return;
  const batch = pending.splice(0, pending.length);
  const xs = [], ys = [], nx = [], ny = [];
  for (const f of batch) {
    view.frames.push(f);
    xs.push(xOf(f)); ys.push(f.novelty);
    if (f.novel) { nx.push(xOf(f)); ny.push(f.novelty); }
  }
  Plotly.extendTraces("novelty", { x: [xs, nx], y: [ys, ny] }, [0, 1]);
  const s = document.getElementById("slider");
  s.max = String(view.frames.length - 1);
  if (!view.ended) { s.value = s.max; showFrame(view.frames.length - 1); }
  if (view.endPending) finishEnd();
}

function end() {
  view.endPending = true;
  if (pending.length === 0 && !drawing) finishEnd();
}

function finishEnd() {
  view.endPending = false;
  view.ended = true;
  document.getElementById("status").textContent = `finished: ${view.frames.length} presentations; slide through time`;
  document.getElementById("slider-box").style.display = "block";
}

document.getElementById("slider").addEventListener("input", (e) => showFrame(Number(e.target.value)));

const ws = new WebSocket(`ws://${location.host}/ws${location.search}`);  // the page's token, if any
ws.onopen = () => { document.getElementById("status").textContent = "live"; };
ws.onmessage = (ev) => {
  const m = JSON.parse(ev.data);
  if (m.type === "init") setup(m);
  else if (m.type === "frame") addFrame(m);
  else if (m.type === "end") end();
};
ws.onclose = () => { if (!view.ended) document.getElementById("status").textContent = `disconnected after ${view.frames.length} presentations`; };
