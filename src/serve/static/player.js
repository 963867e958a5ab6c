// Kinesphere's player: the take of a performance page played as a 3-D stick
// figure over its floor hull (S_c) with its height bar (H_b), and the volume
// curve V = S_c x H_b under it with a cursor. Served by kinesphere-serve
// itself (compiled into it); no library, no inline script (the pages' CSP is
// script-src 'self'). The data is /api/performances/ID/motion (its layout:
// src/serve/motion_data.h).
//
// The element #player carries data-motion (the motion's URL), data-fps (the
// take's rate), data-frames, data-keyframes ("frame:kind ..."), and, kept up
// to date, data-frame: the take's frame shown (0-based), and data-range
// ("FROM-TO" seconds) once a range is dragged on the curve. The clock is
// setTimeout and performance.now, so Chromium's virtual time drives it.
(function () {
  'use strict';
  var root = document.getElementById('player');
  if (!root || !window.DataView) return;
  var FPS = Number(root.getAttribute('data-fps')) || 30;
  var FRAMES = Number(root.getAttribute('data-frames')) || 1;
  var KEYS = (root.getAttribute('data-keyframes') || '').split(' ')
      .filter(Boolean).map(function (s) {
        var p = s.split(':');
        return {frame: Number(p[0]), kind: p[1] || 'max'};
      });
  // A comparison (the compare page): B's motion, its rate, and B's time for
  // each of A's samples at data-warp-rate (the alignment); the pairs'
  // labels at A's frames ("frame:label ...").
  var MOTION_B = root.getAttribute('data-motion-b');
  var FPS_B = Number(root.getAttribute('data-fps-b')) || FPS;
  var WARP_RATE = Number(root.getAttribute('data-warp-rate')) || 30;
  var WARP = (root.getAttribute('data-warp') || '').split(' ')
      .filter(Boolean).map(Number);
  var PAIRS = (root.getAttribute('data-pairs') || '').split(' ')
      .filter(Boolean).map(function (s) {
        var p = s.split(':');
        return {frame: Number(p[0]), label: p[1]};
      });
  var LEFT = '#1f6fb4', RIGHT = '#d0481f', MID = '#333', HULL = '#2a9d8f';
  // Canonical joints (descriptor.h): the left side's and the right side's.
  var LEFT_J = {4: 1, 5: 1, 6: 1, 10: 1, 11: 1, 12: 1, 13: 1};
  var RIGHT_J = {7: 1, 8: 1, 9: 1, 14: 1, 15: 1, 16: 1, 17: 1};
  var HEAD = 3, PELVIS = 0;

  function make(tag, cls, parent, text) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  // ----- The interface (made here: without script the page shows none).
  root.textContent = '';
  var stage = make('div', 'stage', root);
  var canvas = make('canvas', 'body-view', stage);
  canvas.width = 880; canvas.height = 480;
  canvas.setAttribute('aria-label', 'the take as a stick figure; drag to turn');
  var readout = make('div', 'readout', stage);
  var message = make('p', 'player-message', stage, 'Loading the motion\u2026');
  var bar = make('div', 'controls', root);
  function button(label, title, fn) {
    var b = make('button', '', bar, label);
    b.type = 'button'; b.title = title;
    b.addEventListener('click', fn);
    return b;
  }
  var playButton = button('\u25b6 Play', 'play / pause (space)', toggle);
  button('\u2039 key-frame', 'previous key-frame ([)', function () { jumpKey(-1); });
  button('\u2039 frame', 'one frame back (\u2190)', function () { step(-1); });
  button('frame \u203a', 'one frame on (\u2192)', function () { step(1); });
  button('key-frame \u203a', 'next key-frame (])', function () { jumpKey(1); });
  var scrub = make('input', 'scrubber', bar);
  scrub.type = 'range'; scrub.min = 0; scrub.max = FRAMES - 1; scrub.step = 1;
  scrub.value = 0; scrub.setAttribute('aria-label', 'frame');
  var clock = make('span', 'clock', bar);
  var speedLabel = make('label', '', bar, 'speed ');
  var speed = make('select', '', speedLabel);
  [0.25, 0.5, 1, 1.5, 2].forEach(function (v) {
    var o = make('option', '', speed, v + '\u00d7');
    o.value = v; if (v === 1) o.selected = true;
  });
  var views = make('span', 'views', bar);
  [['front', 'from the front'], ['side', 'from the side'],
   ['top', 'from above']].forEach(function (v) {
    var b = make('button', '', views, v[0]);
    b.type = 'button'; b.title = 'view ' + v[1];
    b.addEventListener('click', function () { preset(v[0]); });
  });
  if (MOTION_B) {
    var sync = make('button', 'sync', bar, 'B: aligned to A');
    sync.type = 'button';
    sync.title = 'B follows A through the alignment, or plays at its own time';
    sync.addEventListener('click', function () {
      aligned = !aligned;
      sync.textContent = aligned ? 'B: aligned to A' : 'B: its own time';
      show(sample);
    });
  }
  var curveBox = make('div', 'curve', root);
  var curve = make('canvas', 'curve-view', curveBox);
  curve.width = 880; curve.height = 130;
  curve.title = 'the volume V = S_c \u00d7 H_b; click to go there, drag a range to search for it as a phrase';
  var cursor = make('div', 'cursor', curveBox);
  cursor.setAttribute('data-frame', '0');

  // ----- State.
  var m = null;          // the decoded motion
  var mb = null, sampleB = 0, aligned = true, pairNow = '';  // B, compared
  var sample = 0;        // the sample shown
  var playing = false, last = 0, timer = 0, time = 0;
  var yaw = 0, pitch = 0.12, front = 0, frontB = 0;

  function frameOf(k) { return m ? m.frame[k] : 0; }
  function sampleAt(t) {
    if (!m) return 0;
    var k = Math.round(t * m.rate);
    return Math.max(0, Math.min(m.n - 1, k));
  }
  function show(k) {
    if (!m) return;
    sample = Math.max(0, Math.min(m.n - 1, k));
    var f = frameOf(sample);
    root.setAttribute('data-frame', String(f));
    scrub.value = f;
    clock.textContent = (f / FPS).toFixed(2) + ' s \u00b7 frame ' + f;
    if (mb) showB(f / FPS);
    draw();
    drawCursor();
  }
  function seekTime(t) { time = t; show(sampleAt(t)); }
  // B's time for A's time t: through the alignment (the warp, linear
  // between its samples, held at its ends), or B's own clock.
  function timeB(t) {
    var end = (mb.frame[mb.n - 1]) / FPS_B;
    if (!aligned || !WARP.length) return Math.min(t, end);
    var u = t * WARP_RATE, k = Math.floor(u);
    if (k <= 0) return WARP[0];
    if (k >= WARP.length - 1) return WARP[WARP.length - 1];
    return WARP[k] + (u - k) * (WARP[k + 1] - WARP[k]);
  }
  function showB(t) {
    var tb = timeB(t);
    sampleB = Math.max(0, Math.min(mb.n - 1, Math.round(tb * mb.rate)));
    root.setAttribute('data-frame-b', String(mb.frame[sampleB]));
    var f = Math.round(t * FPS);
    pairNow = '';
    PAIRS.forEach(function (p) {
      if (Math.abs(p.frame - f) <= Math.max(1, FPS * 0.15)) pairNow = p.label;
    });
    root.setAttribute('data-pair', pairNow);
  }
  function step(d) {
    pause();
    if (m) { show(sample + d); time = frameOf(sample) / FPS; }
  }
  function jumpKey(d) {
    if (!m || !KEYS.length) return;
    pause();
    var f = frameOf(sample), pick = null;
    for (var i = 0; i < KEYS.length; ++i) {
      var k = KEYS[d > 0 ? i : KEYS.length - 1 - i].frame;
      if (d > 0 ? k > f : k < f) { pick = k; break; }
    }
    if (pick !== null) seekTime(pick / FPS);
  }
  function tick() {
    if (!playing) return;
    var now = performance.now();
    time += Math.min(0.25, (now - last) / 1000) * Number(speed.value);
    last = now;
    var end = (FRAMES - 1) / FPS;
    if (time >= end) { time = end; show(sampleAt(time)); pause(); return; }
    show(sampleAt(time));
    timer = setTimeout(tick, 1000 / 60);
  }
  function play() {
    if (!m || playing) return;
    if (time >= (FRAMES - 1) / FPS) time = 0;
    playing = true; last = performance.now();
    playButton.textContent = '\u275a\u275a Pause';
    timer = setTimeout(tick, 1000 / 60);
  }
  function pause() {
    if (!playing) return;
    playing = false; clearTimeout(timer);
    playButton.textContent = '\u25b6 Play';
    if (history.replaceState)
      history.replaceState(null, '', '#t=' + (frameOf(sample) / FPS).toFixed(3));
  }
  function toggle() { if (playing) pause(); else play(); }

  // ----- The URL's moment: #t=12.5, #t=12.5&play.
  function fromHash() {
    var h = location.hash.replace(/^#/, '').split('&'), t = null, go = false;
    h.forEach(function (p) {
      if (p.indexOf('t=') === 0) t = parseFloat(p.slice(2));
      if (p === 'play') go = true;
    });
    if (t === null || !isFinite(t)) return;
    if (!m) return;  // read again once the motion is there
    pause();
    seekTime(Math.max(0, Math.min(t, (FRAMES - 1) / FPS)));
    if (go) play();
  }
  window.addEventListener('hashchange', fromHash);

  // ----- Input.
  document.addEventListener('keydown', function (e) {
    var t = e.target && e.target.tagName;
    if (t === 'INPUT' || t === 'SELECT' || t === 'TEXTAREA') return;
    if (e.key === ' ' || e.key === 'Spacebar') toggle();
    else if (e.key === 'ArrowLeft') step(-1);
    else if (e.key === 'ArrowRight') step(1);
    else if (e.key === '[') jumpKey(-1);
    else if (e.key === ']') jumpKey(1);
    else return;
    e.preventDefault();
  });
  scrub.addEventListener('input', function () {
    pause(); seekTime(Number(scrub.value) / FPS);
  });
  var drag = null;
  canvas.addEventListener('pointerdown', function (e) {
    drag = {x: e.clientX, y: e.clientY, yaw: yaw, pitch: pitch};
    if (canvas.setPointerCapture) canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) return;
    yaw = drag.yaw - (e.clientX - drag.x) * 0.01;
    pitch = Math.max(-0.2, Math.min(1.55, drag.pitch + (e.clientY - drag.y) * 0.01));
    draw();
  });
  canvas.addEventListener('pointerup', function () { drag = null; });
  // A range dragged on the curve is a phrase query: the page's phrase form
  // (form.phrase, when the take can be searched) gets its times, and a link
  // under the curve searches it; root's data-range is "FROM-TO" seconds.
  var form = document.querySelector('form.phrase');
  var range = null, rangeBox = null, rangeLink = null, dragged = false;
  function curveX(e) {
    var r = curve.getBoundingClientRect();
    return (e.clientX - r.left) * curve.width / (r.width || 1);
  }
  function showRange(x0, x1) {
    var r = curve.getBoundingClientRect(), k = r.width / curve.width;
    if (!rangeBox) rangeBox = make('div', 'range', curveBox);
    rangeBox.style.left = (Math.min(x0, x1) * k).toFixed(1) + 'px';
    rangeBox.style.width = (Math.abs(x1 - x0) * k).toFixed(1) + 'px';
  }
  function choosePhrase(x0, x1) {
    var a = Math.round(xToFrame(Math.min(x0, x1)) / FPS * 10) / 10;
    var b = Math.round(xToFrame(Math.max(x0, x1)) / FPS * 10) / 10;
    root.setAttribute('data-range', a.toFixed(1) + '-' + b.toFixed(1));
    form.elements.from.value = a.toFixed(1);
    form.elements.to.value = b.toFixed(1);
    if (!rangeLink) {
      rangeLink = make('p', 'phrase-link');
      root.insertBefore(rangeLink, curveBox.nextSibling);
    }
    rangeLink.textContent = '';
    var link = make('a', '', rangeLink,
        'Where else is ' + a.toFixed(1) + '\u2013' + b.toFixed(1) +
        ' s danced?');
    link.href = form.getAttribute('action') + '?from=' + a.toFixed(1) +
        '&to=' + b.toFixed(1);
    make('span', 'facts', rangeLink,
        b - a < 1 ? ' (a phrase is 1 s at least: drag a longer range)' : '');
  }
  curve.addEventListener('pointerdown', function (e) {
    if (!form) return;
    range = {x0: curveX(e)};
    dragged = false;
    if (curve.setPointerCapture) curve.setPointerCapture(e.pointerId);
  });
  curve.addEventListener('pointermove', function (e) {
    if (!range) return;
    var x = curveX(e);
    if (Math.abs(x - range.x0) > 5) dragged = true;
    if (dragged) showRange(range.x0, x);
  });
  curve.addEventListener('pointerup', function (e) {
    if (!range) return;
    if (dragged) choosePhrase(range.x0, curveX(e));
    range = null;
  });
  curve.addEventListener('click', function (e) {
    if (dragged) { dragged = false; return; }  // the end of a range
    var r = curve.getBoundingClientRect();
    var x = (e.clientX - r.left) * curve.width / r.width;
    var f = Math.round(xToFrame(x));
    // A click near a key-frame's marker goes to the key-frame itself.
    KEYS.forEach(function (k) {
      if (Math.abs(frameToX(k.frame) - x) < 6) f = k.frame;
    });
    pause(); seekTime(f / FPS);
  });
  // The key-frame markers and figures of the page's picture.
  Array.prototype.forEach.call(
      document.querySelectorAll('.picture [data-frame]'), function (el) {
        el.style.cursor = 'pointer';
        el.addEventListener('click', function () {
          pause(); seekTime(Number(el.getAttribute('data-frame')) / FPS);
          root.scrollIntoView({block: 'nearest'});
        });
      });

  // ----- The motion (layout: src/serve/motion_data.h).
  function decode(buf) {
    var dv = new DataView(buf);
    var magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1),
                                    dv.getUint8(2), dv.getUint8(3));
    if (magic !== 'KSMO' || dv.getUint32(4, true) !== 2)
      throw new Error('not a motion of version 2');
    var o = {n: dv.getUint32(8, true), p: dv.getUint32(12, true),
             b: dv.getUint32(16, true), v: dv.getUint32(20, true),
             rate: dv.getFloat32(24, true),
             canonical: (dv.getUint32(48, true) & 1) === 1};
    var at = 64;
    o.bones = new Uint16Array(buf, at, 2 * o.b); at += 4 * o.b;
    o.volume = new Float32Array(buf, at, o.n); at += 4 * o.n;
    o.frame = new Uint32Array(buf, at, o.n); at += 4 * o.n;
    o.grid = new Float32Array(buf, at, 4 * o.n); at += 16 * o.n;
    o.pts = new Int16Array(buf, at, 3 * o.n * o.p); at += 6 * o.n * o.p;
    o.ys = new Int16Array(buf, at, 2 * o.n); at += 4 * o.n;
    o.hull = new Int16Array(buf, at, 2 * o.v); at += 4 * o.v;
    o.hullN = new Uint8Array(buf, at, o.n);
    o.hullAt = new Uint32Array(o.n + 1);
    for (var k = 0; k < o.n; ++k) o.hullAt[k + 1] = o.hullAt[k] + o.hullN[k];
    // The floor: the lowest body point of the take.
    var lo = Infinity;
    for (k = 0; k < o.n; ++k)
      if (o.ys[2 * k] !== -32768) lo = Math.min(lo, coord(o, k, 1, o.ys[2 * k]));
    o.floor = isFinite(lo) ? lo : 0;
    o.vmax = 0;
    for (k = 0; k < o.n; ++k)
      if (o.volume[k] === o.volume[k]) o.vmax = Math.max(o.vmax, o.volume[k]);
    return o;
  }
  // Coordinate q on axis a of sample k: each sample has its own grid.
  function coord(mm, k, a, q) {
    return mm.grid[4 * k + a] + mm.grid[4 * k + 3] * q;
  }
  function point(mm, k, j) {
    var i = 3 * (k * mm.p + j);
    if (mm.pts[i] === -32768) return null;
    return [coord(mm, k, 0, mm.pts[i]), coord(mm, k, 1, mm.pts[i + 1]),
            coord(mm, k, 2, mm.pts[i + 2])];
  }
  // The performer's facing at the first sample with hips and shoulders.
  function facing(mm) {
    if (!mm.canonical) return 0;
    for (var k = 0; k < mm.n; k += Math.max(1, Math.floor(mm.n / 50))) {
      var lh = point(mm, k, 10), rh = point(mm, k, 14), ls = point(mm, k, 4),
          rs = point(mm, k, 7);
      if (!lh || !rh || !ls || !rs) continue;
      var hx = rh[0] - lh[0] + rs[0] - ls[0], hz = rh[2] - lh[2] + rs[2] - ls[2];
      if (hx * hx + hz * hz < 1e-12) continue;
      return Math.atan2(hz, -hx);  // the camera in front: along up x right
    }
    return 0;
  }
  function preset(name) {
    yaw = front + (name === 'side' ? Math.PI / 2 : 0);
    pitch = name === 'top' ? 1.55 : 0.12;
    draw();
  }

  // ----- Drawing: each take round its own centre (A on the left and B on
  // the right when there are two), one camera for both.
  function centre(mm, k) {
    var c = mm.canonical ? point(mm, k, PELVIS) : null;
    if (!c) {  // the mean of the points present
      var s = [0, 0, 0], n = 0;
      for (var j = 0; j < mm.p; ++j) {
        var q = point(mm, k, j);
        if (q) { s[0] += q[0]; s[2] += q[2]; ++n; }
      }
      c = n ? [s[0] / n, 0, s[2] / n] : [0, 0, 0];
    }
    return [c[0], mm.floor + 0.9, c[2]];
  }
  function projector(c, dx, turn) {
    var sy = Math.sin(yaw + turn), cy = Math.cos(yaw + turn);
    var sp = Math.sin(pitch), cp = Math.cos(pitch), dist = 7;
    var scale = canvas.height * (mb ? 0.3 : 0.36) * dist;
    return function (p) {
      var x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
      var sx = x * cy - z * sy;
      var up = -x * sy * sp + y * cp - z * cy * sp;
      var depth = x * sy * cp + y * sp + z * cy * cp;  // toward the viewer
      var f = scale / (dist - depth);
      return [canvas.width / 2 + dx + sx * f, canvas.height * 0.55 - up * f, depth];
    };
  }
  function draw() {
    if (!m) return;
    var g = canvas.getContext('2d');
    g.clearRect(0, 0, canvas.width, canvas.height);
    var a = drawTake(g, m, sample, mb ? -canvas.width / 4 : 0, mb ? 'A' : '');
    if (!mb) { readout.textContent = a; return; }
    var b = drawTake(g, mb, sampleB, canvas.width / 4, 'B');
    readout.textContent = 'A: ' + a + '   \u00b7   B: ' + b +
        (pairNow ? '   \u00b7   pair ' + pairNow : '');
  }
  // One take at sample k: its floor grid, hull, height bar and body; returns
  // its V = S_c x H_b text.
  function drawTake(g, mm, k, dx, label) {
    // Each take turned by its own facing: the front view is each's front.
    var turn = mm === mb ? frontB - front : 0;
    var c = centre(mm, k), P = projector(c, dx, turn);
    var x0 = Math.round(c[0] * 2) / 2, z0 = Math.round(c[2] * 2) / 2, i;
    g.strokeStyle = '#e3e3e3'; g.lineWidth = 1;
    for (i = -3; i <= 3; ++i) {
      line(g, P([x0 + i / 2, mm.floor, z0 - 1.5]), P([x0 + i / 2, mm.floor, z0 + 1.5]));
      line(g, P([x0 - 1.5, mm.floor, z0 + i / 2]), P([x0 + 1.5, mm.floor, z0 + i / 2]));
    }
    // S_c: the floor hull, shaded.
    var from = mm.hullAt[k], n = mm.hullN[k], hull = [];
    for (i = 0; i < n; ++i)
      hull.push([coord(mm, k, 0, mm.hull[2 * (from + i)]), mm.floor,
                 coord(mm, k, 2, mm.hull[2 * (from + i) + 1])]);
    var area = 0;
    if (hull.length >= 3) {
      g.beginPath();
      hull.forEach(function (q, i) {
        var s = P(q);
        if (i) g.lineTo(s[0], s[1]); else g.moveTo(s[0], s[1]);
        var r = hull[(i + 1) % hull.length];
        area += q[0] * r[2] - r[0] * q[2];
      });
      g.closePath();
      g.fillStyle = 'rgba(42,157,143,0.22)'; g.fill();
      g.strokeStyle = HULL; g.lineWidth = 1.5; g.stroke();
      area = Math.abs(area) / 2;
    }
    // H_b: the height bar beside the body.
    var lo = mm.ys[2 * k], hi = mm.ys[2 * k + 1], height = NaN;
    if (lo !== -32768) {
      var ylo = coord(mm, k, 1, lo), yhi = coord(mm, k, 1, hi);
      height = yhi - ylo;
      var side = [Math.cos(yaw + turn) * 0.75, 0, -Math.sin(yaw + turn) * 0.75];
      var b0 = P([c[0] + side[0], ylo, c[2] + side[2]]);
      var b1 = P([c[0] + side[0], yhi, c[2] + side[2]]);
      g.strokeStyle = '#7a4fb5'; g.lineWidth = 5; line(g, b0, b1);
      g.lineWidth = 1.5;
      line(g, [b0[0] - 8, b0[1]], [b0[0] + 8, b0[1]]);
      line(g, [b1[0] - 8, b1[1]], [b1[0] + 8, b1[1]]);
      g.fillStyle = '#7a4fb5'; g.font = '13px sans-serif';
      g.fillText('H_b ' + height.toFixed(2) + ' m', b1[0] + 10, (b0[1] + b1[1]) / 2);
    }
    drawBody(g, P, mm, k);
    if (label) {
      g.fillStyle = '#222'; g.font = 'bold 18px sans-serif';
      g.fillText(label, canvas.width / 2 + dx - 6, 40);
    }
    var v = mm.volume[k];
    return 'V ' + (v === v ? v.toFixed(0) + ' L' : '\u2013') +
        ' = S_c ' + (hull.length >= 3 ? area.toFixed(2) : '\u2013') +
        ' m\u00b2 \u00d7 H_b ' + (height === height ? height.toFixed(2) : '\u2013') + ' m';
  }
  function line(g, a, b) {
    g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
  }
  function drawBody(g, P, mm, k) {
    var s = [];
    for (var j = 0; j < mm.p; ++j) {
      var q = point(mm, k, j);
      s.push(q ? P(q) : null);
    }
    var bones = [];
    for (var i = 0; i < mm.b; ++i) {
      var a = s[mm.bones[2 * i]], b = s[mm.bones[2 * i + 1]];
      if (a && b) bones.push([a, b, mm.bones[2 * i + 1]]);
    }
    bones.sort(function (u, w) { return (u[0][2] + u[1][2]) - (w[0][2] + w[1][2]); });
    g.lineCap = 'round'; g.lineWidth = 4;
    bones.forEach(function (e) {
      g.strokeStyle = !mm.canonical ? MID : LEFT_J[e[2]] ? LEFT : RIGHT_J[e[2]] ? RIGHT : MID;
      line(g, e[0], e[1]);
    });
    if (!mm.canonical || !mm.b) {
      g.fillStyle = MID;
      s.forEach(function (q) {
        if (q) { g.beginPath(); g.arc(q[0], q[1], 2.5, 0, 7); g.fill(); }
      });
    }
    if (mm.canonical && s[HEAD]) {
      g.fillStyle = '#f2c14e'; g.strokeStyle = MID; g.lineWidth = 1.5;
      g.beginPath(); g.arc(s[HEAD][0], s[HEAD][1], 9, 0, 7); g.fill(); g.stroke();
    }
  }
  // The curve: V over the take, the key-frames marked, the cursor.
  var PAD = 8;
  function frameToX(f) { return PAD + (curve.width - 2 * PAD) * f / Math.max(1, FRAMES - 1); }
  function xToFrame(x) {
    return Math.max(0, Math.min(FRAMES - 1, (x - PAD) / (curve.width - 2 * PAD) * (FRAMES - 1)));
  }
  function drawCurve() {
    var g = curve.getContext('2d'), h = curve.height, top = 14, bottom = h - 16;
    g.clearRect(0, 0, curve.width, h);
    g.fillStyle = '#555'; g.font = '11px sans-serif';
    g.fillText('V (L), max ' + m.vmax.toFixed(0), PAD, 10);
    g.fillText(((FRAMES - 1) / FPS).toFixed(1) + ' s', curve.width - 44, h - 3);
    g.strokeStyle = '#333'; g.lineWidth = 1.2; g.beginPath();
    var pen = false;
    for (var k = 0; k < m.n; ++k) {
      var v = m.volume[k];
      if (v !== v) { pen = false; continue; }
      var x = frameToX(m.frame[k]), y = bottom - (bottom - top) * v / (m.vmax || 1);
      if (pen) g.lineTo(x, y); else g.moveTo(x, y);
      pen = true;
    }
    g.stroke();
    KEYS.forEach(function (kf) {
      var x = frameToX(kf.frame), up = kf.kind === 'max';
      g.fillStyle = up ? '#c0392b' : '#2471a3';
      g.beginPath();
      if (up) { g.moveTo(x - 5, top + 8); g.lineTo(x + 5, top + 8); g.lineTo(x, top); }
      else { g.moveTo(x - 5, bottom + 2); g.lineTo(x + 5, bottom + 2); g.lineTo(x, bottom + 10); }
      g.fill();
    });
  }
  function drawCursor() {
    var f = frameOf(sample), r = curve.getBoundingClientRect();
    var px = r.width ? frameToX(f) * r.width / curve.width : frameToX(f);
    cursor.style.left = px.toFixed(1) + 'px';
    cursor.setAttribute('data-frame', String(f));
  }

  function load(url) {
    return fetch(url, {credentials: 'same-origin'}).then(function (r) {
      if (r.ok) return r.arrayBuffer();
      return r.json().then(function (j) { throw new Error(j.error); },
                           function () { throw new Error('HTTP ' + r.status); });
    });
  }
  Promise.all([load(root.getAttribute('data-motion')),
               MOTION_B ? load(MOTION_B) : null])
      .then(function (bufs) {
        if (bufs[1]) mb = decode(bufs[1]);
        m = decode(bufs[0]);
        front = facing(m);
        if (mb) frontB = facing(mb);
        message.remove();
        root.setAttribute('data-ready', '1');
        preset('front');
        drawCurve();
        show(0);
        fromHash();
      })
      .catch(function (e) {
        message.className = 'player-message note';
        message.textContent = 'The take cannot be played: ' + e.message +
            ' The key-frames below are from the catalog.';
        root.setAttribute('data-ready', 'error');
      });
})();
