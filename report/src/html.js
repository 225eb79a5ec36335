// report.html's plots (html.rs writes the data into #report-data and inlines uPlot).
// When every plot is drawn, <html data-plots-drawn="N">; an uncaught error sets
// data-report-error (the browser test reads both).
(function () {
  "use strict";
  var root = document.documentElement;
  window.addEventListener("error", function (e) {
    root.setAttribute("data-report-error", String(e.message));
  });
  var D = JSON.parse(document.getElementById("report-data").textContent);
  var STROKES = [[-360, -180, "suction"], [-180, 0, "compression"], [0, 180, "power"], [180, 360, "exhaust"]];
  var expected = 0, drawn = 0;
  function ready() {
    drawn += 1;
    if (drawn === expected) root.setAttribute("data-plots-drawn", String(drawn));
  }
  function fmt(v) {
    if (v == null || !isFinite(v)) return "--";
    var a = Math.abs(v);
    return a !== 0 && (a < 1e-3 || a >= 1e6) ? v.toExponential(4) : Number(v.toPrecision(5)).toString();
  }
  function plotWidth(el) {
    return Math.max(320, Math.min(1200, (el.clientWidth || 1000) - 10));
  }

  // The union of the traces' x values, each trace interpolated linearly inside its
  // own range (null outside it and next to a gap), so the legend reads every line.
  function align(traces) {
    var all = [];
    traces.forEach(function (t) { for (var i = 0; i < t.x.length; i++) if (t.x[i] != null) all.push(t.x[i]); });
    all.sort(function (a, b) { return a - b; });
    var xs = [];
    for (var i = 0; i < all.length; i++) if (xs.length === 0 || all[i] !== xs[xs.length - 1]) xs.push(all[i]);
    var data = [xs];
    traces.forEach(function (t) {
      var idx = [];
      for (var i = 0; i < t.x.length; i++) if (t.x[i] != null) idx.push(i);
      idx.sort(function (a, b) { return t.x[a] - t.x[b]; });
      var px = idx.map(function (i) { return t.x[i]; }), py = idx.map(function (i) { return t.y[i]; });
      var out = new Array(xs.length).fill(null);
      var j = 0, n = px.length;
      if (n > 0) {
        for (var k = 0; k < xs.length; k++) {
          var x = xs[k];
          if (x < px[0] || x > px[n - 1]) continue;
          while (j + 1 < n - 1 && px[j + 1] < x) j++;
          if (x === px[j]) out[k] = py[j];
          else if (j + 1 < n && x === px[j + 1]) out[k] = py[j + 1];
          else if (j + 1 < n && py[j] != null && py[j + 1] != null && px[j + 1] > px[j])
            out[k] = py[j] + (py[j + 1] - py[j]) * (x - px[j]) / (px[j + 1] - px[j]);
        }
      }
      data.push(out);
    });
    return data;
  }

  // Wheel zooms x about the cursor; Shift+drag pans x (uPlot's own drag zooms).
  function zoomPan() {
    return {
      hooks: {
        ready: [function (u) {
          u.over.addEventListener("wheel", function (e) {
            e.preventDefault();
            var sc = u.scales.x, r = u.over.getBoundingClientRect();
            var xv = u.posToVal(e.clientX - r.left, "x");
            var f = e.deltaY < 0 ? 0.8 : 1.25;
            u.setScale("x", { min: xv - (xv - sc.min) * f, max: xv + (sc.max - xv) * f });
          }, { passive: false });
          u.root.addEventListener("mousedown", function (e) {
            if (!e.shiftKey || !u.over.contains(e.target)) return;
            e.stopPropagation();
            e.preventDefault();
            var x0 = e.clientX, min = u.scales.x.min, max = u.scales.x.max, w = u.over.clientWidth;
            function move(ev) {
              var d = (ev.clientX - x0) / w * (max - min);
              u.setScale("x", { min: min - d, max: max - d });
            }
            function up() {
              document.removeEventListener("mousemove", move);
              document.removeEventListener("mouseup", up);
            }
            document.addEventListener("mousemove", move);
            document.addEventListener("mouseup", up);
          }, true);
        }]
      }
    };
  }

  // Strokes named in the plot's top strip, compression and exhaust shaded, dead centres dashed.
  function drawStrokes(u) {
    var ctx = u.ctx, b = u.bbox, px = window.devicePixelRatio || 1;
    ctx.save();
    ctx.beginPath();
    ctx.rect(b.left, b.top, b.width, b.height);
    ctx.clip();
    ctx.font = (12 * px) + "px sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    STROKES.forEach(function (s) {
      var x0 = u.valToPos(s[0], "x", true), x1 = u.valToPos(s[1], "x", true);
      if (x1 < b.left || x0 > b.left + b.width) return;
      if (s[2] === "compression" || s[2] === "exhaust") {
        ctx.fillStyle = "rgba(0,0,0,0.06)";
        ctx.fillRect(x0, b.top, x1 - x0, b.height);
      }
      ctx.fillStyle = "#555";
      ctx.fillText(s[2], (Math.max(x0, b.left) + Math.min(x1, b.left + b.width)) / 2, b.top + 3 * px);
    });
    ctx.setLineDash([6 * px, 4 * px]);
    ctx.strokeStyle = "#999";
    ctx.lineWidth = px;
    [-360, -180, 0, 180, 360].forEach(function (a) {
      var x = u.valToPos(a, "x", true);
      ctx.beginPath();
      ctx.moveTo(x, b.top);
      ctx.lineTo(x, b.top + b.height);
      ctx.stroke();
    });
    ctx.restore();
  }

  function traces(panel) {
    var out = [];
    panel.lines.forEach(function (l) {
      l.segments.forEach(function (s, k) {
        out.push({ label: k === 0 ? l.label : l.label + " (" + (k + 1) + ")", color: l.color, x: s[0], y: s[1] });
      });
    });
    return out;
  }

  // A line plot against crank angle, engine order or time.
  function linePlot(el, o) {
    var series = [{ label: o.xLabel, value: function (u, v) { return fmt(v); } }];
    o.traces.forEach(function (t) {
      series.push({ label: t.label, stroke: t.color, width: 1.5, spanGaps: false, points: { show: false },
        value: function (u, v) { return fmt(v); } });
    });
    var xAxis = { label: o.xLabel };
    if (o.kind === "crank") xAxis.incrs = [1, 2, 5, 10, 15, 30, 45, 90, 180];
    if (o.kind === "orders") xAxis.incrs = [0.5, 1, 2, 5, 10];
    var opts = {
      width: plotWidth(el), height: o.height || 260, title: o.title,
      scales: { x: { time: false } },
      series: series,
      axes: [xAxis, { label: o.yLabel, size: 70 }],
      cursor: { drag: { x: true, y: false } },
      hooks: { ready: [ready] },
      plugins: [zoomPan()]
    };
    if (o.sync) opts.cursor.sync = { key: o.sync, scales: ["x", null] };
    if (o.kind === "crank") opts.hooks.drawClear = [drawStrokes];
    var div = document.createElement("div");
    el.appendChild(div);
    return new uPlot(opts, o.data || align(o.traces), div);
  }

  // A journal orbit inside its clearance circle (uPlot's x-y mode), with the
  // cursor position read out below.
  function orbitPlot(el, panel, clearance) {
    var r = 1.15 * clearance, series = [{}], data = [null];
    traces(panel).forEach(function (t) {
      series.push({ label: t.label, stroke: t.color, width: 1.5, paths: uPlot.paths.linear(), points: { show: false },
        facets: [{ scale: "x", auto: false }, { scale: "y", auto: false }] });
      data.push([t.x, t.y]);
    });
    var box = document.createElement("div");
    var read = document.createElement("div");
    read.className = "readout";
    el.appendChild(box);
    var opts = {
      mode: 2, width: 440, height: 440, title: panel.y_label,
      scales: { x: { time: false, range: [-r, r] }, y: { range: [-r, r] } },
      series: series,
      legend: { live: false },
      axes: [{ label: "x [um]  (+ = major thrust side)" }, { label: "y [um]  (+ = towards head)", size: 60 }],
      cursor: { drag: { x: true, y: true, uni: 20 }, points: { show: false } },
      hooks: {
        ready: [ready],
        drawClear: [function (u) {
          var ctx = u.ctx, cx = u.valToPos(0, "x", true), cy = u.valToPos(0, "y", true);
          var rx = Math.abs(u.valToPos(clearance, "x", true) - cx), ry = Math.abs(u.valToPos(clearance, "y", true) - cy);
          ctx.save();
          ctx.strokeStyle = "#777";
          ctx.setLineDash([6, 4]);
          ctx.beginPath();
          ctx.ellipse(cx, cy, rx, ry, 0, 0, 2 * Math.PI);
          ctx.stroke();
          ctx.restore();
        }],
        setCursor: [function (u) {
          var c = u.cursor;
          read.textContent = c.left == null || c.left < 0 ? "" :
            "x = " + fmt(u.posToVal(c.left, "x")) + " um, y = " + fmt(u.posToVal(c.top, "y")) + " um";
        }]
      }
    };
    box.appendChild(read);
    var div = document.createElement("div");
    box.insertBefore(div, read);
    return new uPlot(opts, data, div);
  }

  // Bars (friction power shares): a table with bars, values as labelled.
  function barTable(el, panel) {
    var max = 0;
    panel.lines.forEach(function (l) { var v = l.segments[0] ? l.segments[0][1][0] : 0; if (v > max) max = v; });
    var t = document.createElement("table");
    t.className = "bars";
    t.innerHTML = "<tr><th>" + panel.y_label + "</th><th></th></tr>";
    panel.lines.forEach(function (l) {
      var v = l.segments[0] ? l.segments[0][1][0] : null;
      var tr = document.createElement("tr");
      var a = document.createElement("td"), b = document.createElement("td"), bar = document.createElement("div");
      a.textContent = l.label + ": " + fmt(v);
      b.className = "bar";
      bar.style.width = (max > 0 && v > 0 ? Math.round(400 * v / max) : 0) + "px";
      bar.style.background = l.color;
      b.appendChild(bar);
      tr.appendChild(a);
      tr.appendChild(b);
      t.appendChild(tr);
    });
    el.appendChild(t);
  }

  var jobs = [];
  document.querySelectorAll("[data-figure]").forEach(function (el) {
    var f = D.figures[el.getAttribute("data-figure")];
    if (!f) return;
    var h = document.createElement("h4");
    h.textContent = f.title;
    el.appendChild(h);
    if (f.kind === "bars") {
      f.panels.forEach(function (p) { barTable(el, p); });
      return;
    }
    var row = el;
    if (f.kind === "orbit") {
      row = document.createElement("div");
      row.className = "panels-row";
      el.appendChild(row);
    }
    f.panels.forEach(function (p) {
      jobs.push(function () {
        if (f.kind === "orbit") return orbitPlot(row, p, f.clearance);
        var xLabel = f.kind === "crank" ? "crank angle [deg]" : (f.x_label || "x");
        return linePlot(el, { kind: f.kind, title: "", xLabel: xLabel, yLabel: p.y_label, traces: traces(p),
          sync: f.kind === "crank" ? "crank-" + el.getAttribute("data-figure") : null });
      });
    });
  });

  // Time series: a selector of results.csv's columns, one synced panel per chosen column.
  var ts = D.timeseries, sel = document.getElementById("ts-select"), tsDiv = document.getElementById("ts-plots");
  var tsPlots = [];
  document.getElementById("ts-note").textContent = ts.rows + " rows in results.csv" +
    (ts.thinned ? "; shown thinned to " + ts.time.length + " points per variable (each interval's smallest and largest value kept)." : ".");
  ts.columns.forEach(function (c, k) {
    var o = document.createElement("option");
    o.value = String(k);
    o.textContent = c.label;
    if (k < 4) o.selected = true;
    sel.appendChild(o);
  });
  function drawSeries(count) {
    tsPlots.forEach(function (p) { p.destroy(); });
    tsPlots = [];
    tsDiv.innerHTML = "";
    Array.prototype.forEach.call(sel.selectedOptions, function (o) {
      var c = ts.columns[Number(o.value)];
      var p = linePlot(tsDiv, { kind: "time", title: c.label, xLabel: "time [s]", yLabel: c.label, height: 200,
        traces: [{ label: c.name, color: "#1f77b4" }], data: [ts.time, c.values], sync: "ts" });
      tsPlots.push(p);
      if (count) count();
    });
  }
  sel.addEventListener("change", function () { drawSeries(null); });
  var initial = Math.min(4, ts.columns.length);
  expected = jobs.length + initial;
  if (expected === 0) root.setAttribute("data-plots-drawn", "0");
  jobs.forEach(function (j) { j(); });
  drawSeries(null);
})();
