// The report page's script (tofarm/report): tables, Chart.js charts, the rotatable 3D view and
// the images, from the JSON in <script id="report-data">. It ends by writing a machine-readable
// status into <pre id="report-status"> (charts and their marks, sections, errors), which the
// browser test reads.
(function () {
  'use strict';
  var status = { state: 'running', errors: [], charts: {}, sections: {} };
  window.addEventListener('error', function (e) { status.errors.push(String(e.message || e)); writeStatus(); });
  var consoleError = console.error;
  console.error = function () {
    status.errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    consoleError.apply(console, arguments);
  };
  var charts = [];
  var data = JSON.parse(document.getElementById('report-data').textContent);
  var cal = data.calibration, ev = data.evaluation, pick = data.pick, cmp = data.comparison;
  var TARGETS = ['shoulder', 'elbow', 'wrist', 'tool'];
  var COLOURS = { shoulder: '#1f77b4', elbow: '#ff7f0e', wrist: '#2ca02c', tool: '#9467bd' };
  var JOINT_COLOURS = { base: '#1f77b4', shoulder: '#9467bd', elbow: '#ff7f0e', wrist: '#2ca02c' };
  // The TCP error bar of docs/calibration.md's bench (deadband 4 µs and backlash 0.3°).
  var TCP_RMS_BAR_MM = 3.0;

  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    for (var k in attrs || {}) {
      if (k === 'text') e.textContent = attrs[k]; else if (k === 'html') e.innerHTML = attrs[k]; else e.setAttribute(k, attrs[k]);
    }
    (children || []).forEach(function (c) { if (c) e.appendChild(c); });
    return e;
  }
  function body(id) { return document.querySelector('#' + id + ' .body'); }
  function sci(v) { return v === null || v === undefined || !isFinite(v) ? '—' : Number(v).toExponential(1); }
  function fmt(v, d) { return v === null || v === undefined || !isFinite(v) ? '—' : Number(v).toFixed(d === undefined ? 3 : d); }
  function table(head, rows) {
    var t = el('table');
    t.appendChild(el('tr', {}, head.map(function (h) { return el('th', { text: h }); })));
    rows.forEach(function (r) {
      t.appendChild(el('tr', {}, r.map(function (c) {
        if (c && c.nodeType) return el('td', {}, [c]);
        if (c && typeof c === 'object') return el('td', { text: c.text, 'class': c.cls || '' });
        return el('td', { text: c });
      })));
    });
    return t;
  }
  function canvas(id, w, h) { return el('canvas', { id: id, width: w, height: h }); }
  function chart(id, config) {
    config.options = config.options || {};
    config.options.animation = false;
    config.options.responsive = false;
    var c = new Chart(document.getElementById(id).getContext('2d'), config);
    charts.push({ id: id, chart: c });
    return c;
  }
  function passText(pass) { return { text: pass ? 'pass' : 'FAIL', cls: pass ? 'pass' : 'fail' }; }
  function gate(name) {
    for (var i = 0; i < cal.gates.length; ++i) if (cal.gates[i].name === name) return cal.gates[i];
    return null;
  }

  // ---- verdict: the first screen ----
  function figure(label, value, unit, bar, atMost, note, digits) {
    var ok = bar === null ? null : (atMost ? value <= bar : value >= bar);
    var f = el('div', { 'class': 'figure' });
    f.appendChild(el('div', { 'class': 'muted', text: label }));
    f.appendChild(el('div', { 'class': 'v ' + (ok === null ? '' : ok ? 'pass' : 'fail'), text: fmt(value, digits) + ' ' + unit }));
    if (bar !== null) {
      f.appendChild(el('div', { text: (atMost ? 'gate ≤ ' : 'gate ≥ ') + fmt(bar, digits === undefined ? 2 : digits) + ' ' + unit +
        (note ? ' (' + note + ')' : '') + (ok ? ' · pass' : ' · FAIL') }));
    }
    if (bar !== null && atMost) {
      // How much of the gate the value uses.
      var frac = Math.max(0, Math.min(1, value / bar));
      var line = el('div', { 'class': 'bar-line' }, [el('span', {})]);
      line.firstChild.style.width = (100 * frac).toFixed(1) + '%';
      line.firstChild.style.background = ok ? '#1d8a4e' : '#c0392b';
      f.appendChild(line);
    } else if (bar === null && note) {
      f.appendChild(el('div', { 'class': 'muted', text: note }));
    }
    return f;
  }
  function renderVerdict() {
    var b = document.getElementById('verdict-body');
    b.textContent = '';
    var passed = cal.gates.filter(function (g) { return g.pass; }).length;
    var head = el('div', {}, [
      el('span', { 'class': 'badge ' + (cal.accepted ? 'pass' : 'fail'), text: cal.accepted ? 'ACCEPTED' : 'REFUSED' }),
      el('span', { text: passed + ' of ' + cal.gates.length + ' quality gates pass · ' + cal.provenance.source + ' · ' + cal.provenance.created })
    ]);
    b.appendChild(head);
    var figs = el('div', { 'class': 'figures' });
    var vr = gate('validation RMS'), vm = gate('validation max');
    figs.appendChild(figure('validation RMS (held-out poses)', cal.validation_rms_mm, 'mm', vr ? vr.bar : null, true));
    figs.appendChild(figure('validation max', cal.validation_max_mm, 'mm', vm ? vm.bar : null, true));
    if (ev) {
      figs.appendChild(figure('TCP error vs simulator truth, RMS', ev.tcp_rms_mm, 'mm', TCP_RMS_BAR_MM, true, 'bench bar'));
      figs.appendChild(figure('TCP error max over ' + ev.poses + ' poses', ev.tcp_max_mm, 'mm', null, true, 'evaluate'));
    } else {
      figs.appendChild(figure('TCP error vs truth', NaN, '', null, true, 'no --evaluation given'));
    }
    var worstR2 = Infinity;
    cal.gates.forEach(function (g) { if (/ r²$/.test(g.name)) worstR2 = Math.min(worstR2, g.value); });
    var r2g = cal.gates.filter(function (g) { return / r²$/.test(g.name); })[0];
    if (isFinite(worstR2)) figs.appendChild(figure('worst sweep r²', worstR2, '', r2g.bar, false, null, 6));
    var rg = gate('refinement residual RMS');
    if (rg) figs.appendChild(figure('refinement residual RMS', rg.value, 'mm', rg.bar, true));
    b.appendChild(figs);
    var failing = cal.gates.filter(function (g) { return !g.pass; });
    if (failing.length) {
      b.appendChild(el('div', { 'class': 'fail', text: 'Gates not met: ' + failing.map(function (g) {
        return g.name + ' ' + fmt(g.value) + (g.at_most ? ' > ' : ' < ') + fmt(g.bar) + (g.unit ? ' ' + g.unit : '');
      }).join('; ') }));
    }
    if (cal.refusals.length) {
      b.appendChild(el('div', { 'class': 'fail', text: 'Refused because:' }));
      b.appendChild(el('ul', {}, cal.refusals.map(function (r) { return el('li', { text: r }); })));
    } else if (failing.length === 0) {
      b.appendChild(el('div', { 'class': 'muted', text: 'Every gate passes; the tables and charts below show by how much.' }));
    }
    var rejected = 0;
    cal.sweeps.forEach(function (s) { s.points.forEach(function (p) { if (!p.kept) ++rejected; }); });
    b.appendChild(el('div', { 'class': 'muted', text: rejected + ' sweep point(s) rejected · ' + cal.procedure.captures +
      ' captures, ' + cal.procedure.moves + ' moves, ' + cal.procedure.poses_missing_targets + ' pose(s) missing a target, ' +
      fmt(cal.procedure.real_hardware_s, 0) + ' s on real hardware (timing model)' +
      (cal.procedure.phases ? ': ' + cal.procedure.phases.map(function (p) {
        return p.phase + ' ' + fmt(p.real_hardware_s, 1) + ' s';
      }).join(', ') : '') }));
  }

  // ---- parameters and gates ----
  function renderParameters() {
    var b = body('parameters');
    var rows = cal.servos.map(function (s) {
      return [s.joint, s.calibrated ? 'calibrated' : 'nominal', fmt(s.gain_deg_per_us, 5) + ' ± ' + sci(s.gain_sigma_deg_per_us),
        fmt(s.offset_deg, 3) + ' ± ' + fmt(s.offset_sigma_deg, 3), s.calibrated ? fmt(s.r2, 6) : '—', fmt(s.residual_rms_deg, 3),
        String(s.points_used), String(s.rejected)];
    });
    b.appendChild(table(['servo', 'status', 'gain °/µs ± 1σ', 'offset ° ± 1σ', 'r²', 'residual RMS °', 'points', 'rejected'], rows));
    var p = cal.base_point_C_mm, ps = cal.base_point_sigma_mm, rs = cal.rotation_sigma_deg;
    var geo = [['base point in C, mm', p.map(function (v) { return fmt(v, 2); }).join(', ') + ' ± ' + ps.map(function (v) { return fmt(v, 3); }).join(', ')],
      ['rotation of B in C, 1σ about x, y, z (°)', rs.map(function (v) { return fmt(v, 4); }).join(', ')]];
    cal.geometry.forEach(function (g) {
      geo.push([g.name + ', mm', fmt(g.value_mm, 2) + (g.sigma_mm > 0 ? ' ± ' + fmt(g.sigma_mm, 3) : ' (held: nominal)')]);
    });
    var r = cal.refinement;
    geo.push(['refinement', (r.converged ? 'converged' : 'NOT converged') + ' in ' + r.iterations + ' iterations, cost ' +
      r.initial_cost.toPrecision(4) + ' → ' + r.final_cost.toPrecision(4) + ', ' + r.observations + ' targets']);
    if (r.sigma_source === 'measurement_noise' && r.variance_factor > 0) {
      geo.push(['what 1σ means', "the targets' measured noise propagated (precision); the residuals are " +
        fmt(Math.sqrt(r.variance_factor), 1) + '× that noise (systematic errors: √variance factor × 1σ allows for them)']);
    }
    b.appendChild(el('h3', { text: 'Base frame and geometry' }));
    b.appendChild(table(['quantity', 'value ± 1σ'], geo));
  }
  // A gate's row: name, value, bar (digits by its kind), pass.
  function gateRow(g) {
    var yesNo = / converged$/.test(g.name);
    var digits = / r²$/.test(g.name) ? 6 : /points|poses/.test(g.unit) && !/%/.test(g.unit) ? 0 : /%/.test(g.unit) ? 1 : 3;
    var v = yesNo ? (g.value ? 'yes' : 'no') : fmt(g.value, digits);
    var bar = yesNo ? 'yes' : (g.at_most ? '≤ ' : '≥ ') + fmt(g.bar, digits === 6 ? 4 : digits === 3 ? 2 : digits);
    return [g.name, v + (g.unit ? ' ' + g.unit : ''), bar + (g.unit && !yesNo ? ' ' + g.unit : ''), passText(g.pass)];
  }
  function renderGates() {
    body('gates').appendChild(table(['gate', 'value', 'bar', ''], cal.gates.map(gateRow)));
  }

  // ---- sweeps: the paper's Fig. 6 ----
  function renderSweeps() {
    var b = body('sweeps');
    var grid = el('div', { 'class': 'two' });
    b.appendChild(grid);
    cal.sweeps.forEach(function (s) {
      var cell = el('div', {});
      cell.appendChild(el('h3', { text: s.joint + ': gain ' + fmt(s.gain_deg_per_us, 5) + ' °/µs, offset ' + fmt(s.offset_deg, 3) +
        ' °, r² ' + fmt(s.r2, 6) + ', residual RMS ' + fmt(s.residual_rms_deg, 3) + ' °' }));
      var id = 'sweep-' + s.joint, rid = 'residual-' + s.joint;
      cell.appendChild(canvas(id, 640, 240));
      cell.appendChild(canvas(rid, 640, 130));
      var rejected = s.points.filter(function (p) { return !p.kept; });
      cell.appendChild(el('div', { 'class': rejected.length ? 'fail' : 'muted', text: rejected.length ?
        rejected.map(function (p) { return 'rejected ' + fmt(p.pulse_us, 0) + ' µs: ' + p.reason; }).join('; ') : 'no point rejected' }));
      grid.appendChild(cell);
      var kept = s.points.filter(function (p) { return p.kept; });
      var lo = Math.min.apply(null, s.points.map(function (p) { return p.pulse_us; }));
      var hi = Math.max.apply(null, s.points.map(function (p) { return p.pulse_us; }));
      var pad = 0.04 * Math.max(1, hi - lo);
      var line = [lo, hi].map(function (u) { return { x: u, y: s.offset_deg + s.gain_deg_per_us * (u - 1500) }; });
      var colour = JOINT_COLOURS[s.joint] || '#333';
      chart(id, { type: 'scatter', data: { datasets: [
        { label: 'measured', data: kept.map(function (p) { return { x: p.pulse_us, y: p.angle_deg }; }), backgroundColor: colour, pointRadius: 4 },
        { label: 'rejected', data: rejected.map(function (p) { return { x: p.pulse_us, y: p.angle_deg, reason: p.reason }; }),
          backgroundColor: '#111', pointStyle: 'crossRot', pointRadius: 8, borderColor: '#111', borderWidth: 2 },
        { label: 'fitted line', data: line, type: 'line', borderColor: '#555', borderWidth: 1, pointRadius: 0, showLine: true }] },
        options: { plugins: { legend: { labels: { usePointStyle: true } }, tooltip: { callbacks: { label: function (c) { return (c.raw.reason ? c.raw.reason + ' ' : '') + fmt(c.raw.x, 0) + ' µs, ' + fmt(c.raw.y, 3) + ' °'; } } } },
          scales: { x: { min: lo - pad, max: hi + pad, ticks: { includeBounds: false }, title: { display: true, text: 'pulse width, µs' } },
            y: { grace: '8%', title: { display: true, text: 'measured angle, °' } } } } });
      chart(rid, { type: 'scatter', data: { datasets: [
        { label: 'residual, kept', data: kept.map(function (p) { return { x: p.pulse_us, y: p.residual_deg }; }), backgroundColor: colour },
        { label: 'residual, rejected', data: rejected.map(function (p) { return { x: p.pulse_us, y: p.residual_deg }; }), backgroundColor: '#111',
          pointStyle: 'crossRot', pointRadius: 8, borderColor: '#111', borderWidth: 2 }] },
        options: { plugins: { legend: { display: false } }, scales: { x: { min: lo - pad, max: hi + pad, ticks: { includeBounds: false }, title: { display: true, text: 'pulse width, µs' } },
          y: { grace: '15%', title: { display: true, text: 'residual, °' } } } } });
    });
  }

  // ---- the rotatable 3D view: Fig. 5 and 7 ----
  function renderSpace() {
    var b = body('space');
    b.appendChild(el('div', { 'class': 'muted', text: 'Camera frame C (x right, y down, z forward), mm, drawn with C\'s −y up. ' +
      'Drag to turn the view; the legend hides a set.' }));
    var sets = [];  // {label, colour, style, points: [[x,y,z]], line}
    function add(label, colour, style, points, line, radius) { sets.push({ label: label, colour: colour, style: style, points: points, line: !!line, radius: radius === undefined ? 3 : radius }); }
    var base = [], sweeps = {};
    cal.poses.forEach(function (p) {
      TARGETS.forEach(function (t) {
        var q = p.targets_C_mm[t];
        if (!q) return;
        if (p.role === 'base') base.push(q);
        if (p.role === 'sweep') (sweeps[p.swept] = sweeps[p.swept] || []).push(q);
      });
    });
    add('base rotation', '#1f77b4', 'circle', base);
    Object.keys(sweeps).forEach(function (j) { add(j + ' sweep', JOINT_COLOURS[j] || '#333', 'circle', sweeps[j]); });
    var meas = [], pred = [];
    cal.validation.forEach(function (v) {
      TARGETS.forEach(function (t) {
        if (v.measured_C_mm[t]) meas.push(v.measured_C_mm[t]);
        if (v.predicted_C_mm[t]) pred.push(v.predicted_C_mm[t]);
      });
    });
    add('validation measured', '#111', 'rect', meas, false, 4);
    add('validation predicted', '#e377c2', 'crossRot', pred, false, 6);
    if (cal.base_axis) {
      var a = cal.base_axis;
      cal.base_axis.circles.forEach(function (c, i) {
        var n = c.normal_C, u = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
        var d = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
        u = [u[0] - d * n[0], u[1] - d * n[1], u[2] - d * n[2]];
        var l = Math.hypot(u[0], u[1], u[2]); u = u.map(function (x) { return x / l; });
        var w = [n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]];
        var pts = [];
        for (var k = 0; k <= 72; ++k) {
          var t = 2 * Math.PI * k / 72, cs = Math.cos(t) * c.radius_mm, sn = Math.sin(t) * c.radius_mm;
          pts.push([c.center_C_mm[0] + cs * u[0] + sn * w[0], c.center_C_mm[1] + cs * u[1] + sn * w[1], c.center_C_mm[2] + cs * u[2] + sn * w[2]]);
        }
        add(i === 0 ? 'fitted base circles' : '', '#7f7f7f', 'circle', pts, true, 0);
      });
      var p0 = a.point_C_mm, dir = a.direction_C, L = 250;
      add('fitted base axis', '#000', 'circle', [[p0[0] - L * dir[0], p0[1] - L * dir[1], p0[2] - L * dir[2]],
        [p0[0] + L * dir[0], p0[1] + L * dir[1], p0[2] + L * dir[2]]], true, 0);
    }
    var all = [];
    sets.forEach(function (s) { all = all.concat(s.points); });
    var centre = [0, 1, 2].map(function (k) { return all.reduce(function (acc, p) { return acc + p[k]; }, 0) / Math.max(1, all.length); });
    var span = 1;
    all.forEach(function (p) { span = Math.max(span, Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2])); });
    var view = { az: 0.6, el: 0.35 };
    function project(p) {
      var dx = p[0] - centre[0], dy = -(p[1] - centre[1]), dz = p[2] - centre[2];
      var x1 = Math.cos(view.az) * dx + Math.sin(view.az) * dz, z1 = -Math.sin(view.az) * dx + Math.cos(view.az) * dz;
      return { x: x1, y: Math.cos(view.el) * dy - Math.sin(view.el) * z1 };
    }
    function datasets() {
      return sets.map(function (s) {
        return { label: s.label, data: s.points.map(project), showLine: s.line, borderColor: s.colour, backgroundColor: s.colour,
          pointStyle: s.style, pointRadius: s.radius, borderWidth: s.line ? 1 : 1 };
      });
    }
    b.appendChild(canvas('space-3d', 900, 640));
    var c = chart('space-3d', { type: 'scatter', data: { datasets: datasets() }, options: {
      plugins: { legend: { labels: { filter: function (item) { return item.text !== ''; } } }, tooltip: { enabled: false } },
      scales: { x: { min: -1.05 * span, max: 1.05 * span, ticks: { display: false }, grid: { display: false },
        title: { display: true, text: 'drag to turn · ' + Math.round(2 * span) + ' mm across' } },
        y: { min: -0.75 * span, max: 0.75 * span, ticks: { display: false }, grid: { display: false } } } } });
    var cv = document.getElementById('space-3d'), drag = null;
    cv.addEventListener('mousedown', function (e) { drag = { x: e.clientX, y: e.clientY, az: view.az, el: view.el }; });
    window.addEventListener('mouseup', function () { drag = null; });
    cv.addEventListener('mousemove', function (e) {
      if (!drag) return;
      view.az = drag.az + (e.clientX - drag.x) * 0.01;
      view.el = Math.max(-1.5, Math.min(1.5, drag.el + (e.clientY - drag.y) * 0.01));
      var ds = datasets();
      c.data.datasets.forEach(function (d, i) { d.data = ds[i].data; });
      c.update('none');
    });
  }

  // ---- images: Fig. 4, and the pick's mask ----
  var SVGNS = 'http://www.w3.org/2000/svg';
  function svgImage(uri, w, h, scale, marks) {
    var s = document.createElementNS(SVGNS, 'svg');
    s.setAttribute('width', w * scale); s.setAttribute('height', h * scale); s.setAttribute('viewBox', '0 0 ' + w + ' ' + h);
    var im = document.createElementNS(SVGNS, 'image');
    im.setAttribute('href', uri); im.setAttribute('width', w); im.setAttribute('height', h);
    im.setAttribute('style', 'image-rendering: pixelated');
    s.appendChild(im);
    (marks || []).forEach(function (m) {
      var e = document.createElementNS(SVGNS, m.tag);
      for (var k in m.attrs) e.setAttribute(k, m.attrs[k]);
      if (m.text) e.textContent = m.text;
      s.appendChild(e);
    });
    return s;
  }
  function targetMarks(targets) {
    var marks = [];
    targets.forEach(function (t) {
      var colour = t.name ? COLOURS[t.name] : '#fff';
      marks.push({ tag: 'circle', attrs: { cx: t.u, cy: t.v, r: 4, fill: 'none', stroke: colour, 'stroke-width': 0.8 } });
      marks.push({ tag: 'text', text: (t.name || 'unnamed') + (t.doubt ? ' (doubt)' : ''), attrs: { x: t.u + 5, y: t.v - 3, fill: colour,
        stroke: '#000', 'stroke-width': 0.25, style: 'font: bold 4.5px system-ui, sans-serif' } });
    });
    return marks;
  }
  function renderCapture() {
    var b = body('capture');
    var k = cal.capture;
    if (!k) { b.appendChild(el('div', { 'class': 'muted', text: 'The results hold no capture (a recorded or replayed run).' })); return; }
    b.appendChild(el('div', { 'class': 'muted', text: 'Pose ' + k.pose + ' (' + k.role + '): the amplitude image with the segmented pixels ' +
      'tinted orange (threshold ' + fmt(k.threshold, 1) + ') and each target\'s Eq. 5 centroid and name; the range image, ' +
      fmt(k.range_min_m, 3) + '–' + fmt(k.range_max_m, 3) + ' m, dark blue near to light yellow far, magenta invalid.' }));
    var marks = targetMarks(k.targets);
    b.appendChild(el('div', { 'class': 'row' }, [el('div', { 'class': 'cell' }, [svgImage(k.amplitude_png, k.width, k.height, 3.5, marks)]),
      el('div', { 'class': 'cell' }, [svgImage(k.range_png, k.width, k.height, 3.5, marks)])]));
    b.appendChild(table(['target', 'u px', 'v px', 'pixels', 'p_C mm', 'doubt'], k.targets.map(function (t) {
      return [t.name || 'unnamed', fmt(t.u, 2), fmt(t.v, 2), String(t.pixels), t.p_C_mm ? t.p_C_mm.map(function (v) { return fmt(v, 1); }).join(', ') : '—', t.doubt || ''];
    })));
  }
  function renderPick() {
    var b = body('pick');
    if (!pick) { b.appendChild(el('div', { 'class': 'muted', text: 'No pick results given (tofarm report --pick FILE, from tofarm pick --results FILE).' })); return; }
    var r = pick.result, k = pick.capture;
    var verdict = r.grasped === true ? 'GRASPED' : r.grasped === false ? 'NOT GRASPED' : 'attempted';
    b.appendChild(el('div', {}, [el('span', { 'class': r.grasped ? 'pass' : 'fail', text: (r.mode || 'pick') + ': ' + verdict }),
      el('span', { text: (r.lifted_mm !== undefined && r.lifted_mm !== null ? ' · lifted ' + fmt(r.lifted_mm, 1) + ' mm' : '') +
        (r.pushed_mm !== undefined && r.pushed_mm !== null ? ' · pushed ' + fmt(r.pushed_mm, 1) + ' mm before closing' : '') +
        (r.object && r.object.error_mm !== undefined ? ' · location error ' + fmt(r.object.error_mm, 2) + ' mm (axis point vs truth)' : '') +
        (r.reason ? ' · ' + r.reason : '') })]));
    var marks = [];
    k.objects.forEach(function (o) {
      var bx = o.box_px;
      marks.push({ tag: 'rect', attrs: { x: bx[0] - 0.5, y: bx[1] - 0.5, width: bx[2] - bx[0] + 1, height: bx[3] - bx[1] + 1, fill: 'none', stroke: '#00c8ff', 'stroke-width': 0.6 } });
      if (o.axis_px) {
        marks.push({ tag: 'path', attrs: { d: 'M' + (o.axis_px[0] - 4) + ' ' + o.axis_px[1] + 'h8M' + o.axis_px[0] + ' ' + (o.axis_px[1] - 4) + 'v8', stroke: '#ff2d55', 'stroke-width': 0.9 } });
      }
      marks.push({ tag: 'text', text: o.name + ' ' + fmt(o.width_mm, 1) + '×' + fmt(o.height_mm, 1) + ' mm', attrs: { x: bx[2] + 3, y: bx[1] + 4, fill: '#00c8ff', stroke: '#000', 'stroke-width': 0.25, style: 'font: bold 5px system-ui, sans-serif' } });
    });
    b.appendChild(el('div', { 'class': 'muted', text: 'Left: the scene\'s amplitude with the background-subtraction segment tinted and the axis point (red cross, projected). ' +
      'Middle: the mask (' + fmt(100 * k.changed_fraction, 2) + '% of the pixels changed). Right: range.' }));
    b.appendChild(el('div', { 'class': 'row' }, [svgImage(k.amplitude_png, k.width, k.height, 2.4, marks), svgImage(k.mask_png, k.width, k.height, 2.4, marks),
      svgImage(k.range_png, k.width, k.height, 2.4, marks)]));
    if (r.object) {
      b.appendChild(table(['object', 'axis p_C mm', 'width mm', 'height mm', 'truth p_C mm', 'error mm'], [[r.object.name,
        r.object.p_C_mm.map(function (v) { return fmt(v, 1); }).join(', '), fmt(r.object.width_mm, 1), fmt(r.object.height_mm, 1),
        r.object.truth_C_mm ? r.object.truth_C_mm.map(function (v) { return fmt(v, 1); }).join(', ') : '—', fmt(r.object.error_mm, 2)]]));
    }
    if (r.phases) {
      b.appendChild(table(['phase', 'time s'], r.phases.map(function (p) { return [p.name, fmt(p.time_s, 2)]; })));
    }
  }

  // ---- validation residuals and the TCP histogram ----
  function renderValidation() {
    var b = body('validation');
    b.appendChild(el('h3', { text: 'Validation: |predicted − measured| per held-out pose and target (gate: RMS ≤ ' +
      fmt((gate('validation RMS') || {}).bar, 1) + ' mm, max ≤ ' + fmt((gate('validation max') || {}).bar, 1) + ' mm)' }));
    b.appendChild(canvas('validation-chart', 900, 260));
    var labels = cal.validation.map(function (v) { return 'pose ' + v.index; });
    chart('validation-chart', { type: 'bar', data: { labels: labels, datasets: TARGETS.filter(function (t) {
      return cal.validation.some(function (v) { return v.error_mm[t] !== undefined && v.error_mm[t] !== null; });
    }).map(function (t) {
      return { label: t, backgroundColor: COLOURS[t], data: cal.validation.map(function (v) { return v.error_mm[t]; }) };
    }) }, options: { scales: { y: { title: { display: true, text: 'error, mm' }, beginAtZero: true } } } });
    if (!ev) {
      b.appendChild(el('div', { 'class': 'muted', text: 'No simulator truth given (tofarm report --evaluation FILE, from tofarm evaluate --json).' }));
      return;
    }
    b.appendChild(el('h3', { text: 'Tool-centre-point error against the simulator\'s truth over ' + ev.poses + ' random reachable poses: RMS ' +
      fmt(ev.tcp_rms_mm) + ' mm, max ' + fmt(ev.tcp_max_mm) + ' mm; base point ' + fmt(ev.base_point_error_mm) + ' mm, base axis ' +
      fmt(ev.base_axis_error_deg, 4) + ' °' }));
    var e = ev.tcp_errors_mm, hi = Math.max.apply(null, e.concat([1e-9])), bins = Math.max(5, Math.min(30, Math.ceil(Math.sqrt(e.length)) + 2));
    var w = hi / bins, counts = new Array(bins).fill(0);
    e.forEach(function (x) { counts[Math.min(bins - 1, Math.floor(x / w))] += 1; });
    b.appendChild(canvas('tcp-histogram', 900, 240));
    chart('tcp-histogram', { type: 'bar', data: { labels: counts.map(function (_, i) { return fmt(i * w, 2) + '–' + fmt((i + 1) * w, 2); }),
      datasets: [{ label: 'poses', data: counts, backgroundColor: '#4c78a8' }] },
      options: { scales: { x: { title: { display: true, text: 'TCP error, mm' } }, y: { title: { display: true, text: 'poses' }, beginAtZero: true } } } });
    b.appendChild(table(['servo', 'gain error %', 'offset error °'], ev.servos.map(function (s) {
      return [s.joint + (s.calibrated ? '' : ' (nominal)'), fmt(s.gain_error_percent, 3), fmt(s.offset_error_deg, 3)];
    })));
  }

  // ---- a second calibration beside the first (report --compare) ----
  function renderComparison() {
    var b = body('comparison');
    if (!cmp) {
      b.appendChild(el('div', { 'class': 'muted', text: 'No second calibration given (tofarm report --compare FILE, from tofarm calibrate [--markerless] --results FILE).' }));
      return;
    }
    var A = cmp.a, B = cmp.b;
    function label(s, letter) { return letter + ': ' + (s.method === 'markerless' ? 'markerless (shape fit)' : 'discs'); }
    var la = label(A, 'A'), lb = label(B, 'B');
    b.appendChild(el('div', { 'class': 'muted', text: la + ' = ' + A.name + ' (' + A.source + ', ' + A.created + '); ' +
      lb + ' = ' + B.name + ' (' + B.source + ', ' + B.created + '). Differences are B − A.' }));
    function pt(p, d) { return p.map(function (v) { return fmt(v, d); }).join(', '); }
    var x = cmp.X_CB;
    b.appendChild(el('h3', { text: 'Camera to base (X_CB): B − A moves the base point by ' + fmt(x.translation_distance_mm, 2) +
      ' mm and turns the base frame by ' + (x.rotation_difference_deg === null ? '— (a file has no R_CB: written by an older tofarm)' : fmt(x.rotation_difference_deg, 3) + '°') }));
    b.appendChild(table(['', 'base point in C, mm', '1σ, mm'], [
      [la, pt(A.base_point_C_mm, 2), pt(A.base_point_sigma_mm, 3)],
      [lb, pt(B.base_point_C_mm, 2), pt(B.base_point_sigma_mm, 3)],
      ['B − A', pt(x.translation_difference_mm, 2) + ' (|d| ' + fmt(x.translation_distance_mm, 2) + ')', '']]));
    b.appendChild(el('h3', { text: 'Servo maps (gain; offset: the angle at 1500 µs), B − A beside them' }));
    b.appendChild(table(['servo', 'A gain °/µs ± 1σ', 'B gain °/µs ± 1σ', 'B − A gain %', 'A offset ° ± 1σ', 'B offset ° ± 1σ', 'B − A offset °'],
      cmp.servos.map(function (s) {
        function st(i) { return s.calibrated[i] ? '' : ' (nominal)'; }
        return [s.joint, fmt(s.gain_deg_per_us[0], 5) + ' ± ' + sci(s.gain_sigma_deg_per_us[0]) + st(0),
          fmt(s.gain_deg_per_us[1], 5) + ' ± ' + sci(s.gain_sigma_deg_per_us[1]) + st(1), fmt(s.gain_difference_percent, 3),
          fmt(s.offset_deg[0], 3) + ' ± ' + fmt(s.offset_sigma_deg[0], 3), fmt(s.offset_deg[1], 3) + ' ± ' + fmt(s.offset_sigma_deg[1], 3),
          fmt(s.offset_difference_deg, 3)];
      })));
    b.appendChild(canvas('comparison-chart', 700, 220));
    chart('comparison-chart', { type: 'bar', data: { labels: cmp.servos.map(function (s) { return s.joint; }), datasets: [
      { label: 'B − A offset, °', backgroundColor: '#4c78a8', data: cmp.servos.map(function (s) { return s.offset_difference_deg; }) },
      { label: 'B − A gain, %', backgroundColor: '#f58518', data: cmp.servos.map(function (s) { return s.gain_difference_percent; }) }] },
      options: { scales: { y: { title: { display: true, text: '° or %' } } } } });
    function verdict(s) { return { text: s.accepted ? 'accepted' : 'REFUSED', cls: s.accepted ? 'pass' : 'fail' }; }
    function truth(s, k, d) { return s.truth ? fmt(s.truth[k], d) : '— (no evaluation given)'; }
    var rows = [['verdict', verdict(A), verdict(B), ''],
      ['fit residual RMS, mm (A: ' + (A.method === 'markerless' ? 'points to surface' : 'targets') + ', B: ' +
        (B.method === 'markerless' ? 'points to surface' : 'targets') + ')', fmt(A.fit_residual_rms_mm, 3), fmt(B.fit_residual_rms_mm, 3), ''],
      ['fit observations', String(A.fit_observations), String(B.fit_observations), ''],
      ['validation (held-out poses) RMS, mm', fmt(A.validation_rms_mm, 3), fmt(B.validation_rms_mm, 3), ''],
      ['validation max, mm', fmt(A.validation_max_mm, 3), fmt(B.validation_max_mm, 3), ''],
      ['captures', String(A.captures), String(B.captures), ''],
      ['real-hardware time by the timing model, s', fmt(A.real_hardware_s, 1), fmt(B.real_hardware_s, 1), ''],
      ['TCP error vs truth, RMS mm', truth(A, 'tcp_rms_mm'), truth(B, 'tcp_rms_mm'), fmt(cmp.tcp_rms_difference_mm, 3)],
      ['TCP error vs truth, max mm', truth(A, 'tcp_max_mm'), truth(B, 'tcp_max_mm'), ''],
      ['base point error vs truth, mm', truth(A, 'base_point_error_mm'), truth(B, 'base_point_error_mm'), ''],
      ['base axis error vs truth, °', truth(A, 'base_axis_error_deg', 4), truth(B, 'base_axis_error_deg', 4), '']];
    b.appendChild(el('h3', { text: 'Figures of each (validation: A\'s and B\'s own measures, ' +
      'target error for discs, point-to-surface distance for markerless)' }));
    b.appendChild(table(['', la, lb, 'B − A'], rows));
    [[la, A], [lb, B]].forEach(function (p) {
      b.appendChild(el('h3', { text: 'Gates of ' + p[0] + ': ' + p[1].gates.filter(function (g) { return g.pass; }).length + ' of ' + p[1].gates.length + ' pass' }));
      b.appendChild(table(['gate', 'value', 'bar', ''], p[1].gates.map(gateRow)));
      if (p[1].refusals.length) b.appendChild(el('ul', { 'class': 'fail' }, p[1].refusals.map(function (r) { return el('li', { text: r }); })));
    });
  }

  function renderProvenance() {
    var p = cal.provenance, rows = [['calibration: tofarm version', p.tofarm_version], ['calibration: source', p.source],
      ['calibration: date', p.created], ['calibration: command line', p.command_line]];
    if (ev) rows.push(['evaluation', ev.poses + ' poses against the simulator\'s truth']);
    if (cmp) rows.push(['compared with', cmp.b.name + ' (' + cmp.b.method + ', ' + cmp.b.source + ', ' + cmp.b.created + ')']);
    if (pick) {
      rows.push(['pick: source', pick.provenance.source], ['pick: date', pick.provenance.created], ['pick: command line', pick.provenance.command_line]);
    }
    var r = data.report;
    rows.push(['report: tofarm version', r.tofarm_version], ['report: date', r.created], ['report: command line', r.command_line]);
    body('provenance').appendChild(table(['', ''], rows));
  }

  function writeStatus() {
    var s = document.getElementById('report-status');
    if (s) s.textContent = JSON.stringify(status, null, 1);
  }
  // A chart rendered: its marks (points, bars, line vertices) and its canvas has painted pixels.
  function inkOf(canvasEl) {
    var ctx = canvasEl.getContext('2d'), img = ctx.getImageData(0, 0, canvasEl.width, canvasEl.height).data, n = 0;
    for (var i = 3; i < img.length; i += 16) if (img[i] !== 0) ++n;
    return n;
  }

  var steps = [['verdict', renderVerdict], ['parameters', renderParameters], ['gates', renderGates], ['sweeps', renderSweeps],
    ['space', renderSpace], ['capture', renderCapture], ['pick', renderPick], ['validation', renderValidation],
    ['comparison', renderComparison], ['provenance', renderProvenance]];
  steps.forEach(function (s) {
    try {
      s[1]();
      status.sections[s[0]] = 'ok';
    } catch (e) {
      status.sections[s[0]] = 'failed';
      status.errors.push(s[0] + ': ' + (e && e.message ? e.message : String(e)));
    }
  });
  var toc = document.getElementById('toc');
  if (toc) toc.textContent = '';
  charts.forEach(function (c) {
    var marks = 0;
    c.chart.data.datasets.forEach(function (d, i) { marks += c.chart.getDatasetMeta(i).data.length; });
    status.charts[c.id] = { marks: marks, ink: inkOf(document.getElementById(c.id)) };
  });
  status.images = document.querySelectorAll('svg image').length;
  status.state = 'done';
  writeStatus();
})();
