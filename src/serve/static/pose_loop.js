// The pose results' small loops: each result of a poses-like page plays the
// 1.4 s its descriptor compares (0.7 s before and after the key-frame) as a
// stick figure seen from the front, over and over; the still figure (the
// page's SVG) shows again while the pointer is over the result, and where
// the script does not run. Served by kinesphere-serve itself (no inline
// script: the CSP is script-src 'self').
//
// Each element with data-motion (the window's /api/performances/ID/motion
// URL, layout: src/serve/motion_data.h) gets a canvas; data-key-frame is the
// key-frame (0-based frame of the take). Kept up to date on the canvas:
// data-frame, the take's frame drawn. The clock is setTimeout, so that
// Chromium's virtual time drives it.
(function() {
'use strict';
if (!window.DataView || !window.fetch) return;
var LEFT = '#1f6fb4', RIGHT = '#d0481f', MID = '#333';
var LEFT_J = {4: 1, 5: 1, 6: 1, 10: 1, 11: 1, 12: 1, 13: 1};
var RIGHT_J = {7: 1, 8: 1, 9: 1, 14: 1, 15: 1, 16: 1, 17: 1};
var HEAD = 3, W = 180, H = 200;

function decode(buf) {
  var dv = new DataView(buf);
  if (dv.getUint32(4, true) !== 2) throw new Error('not a motion of version 2');
  var o = {
    n: dv.getUint32(8, true),
    p: dv.getUint32(12, true),
    b: dv.getUint32(16, true),
    rate: dv.getFloat32(24, true),
    canonical: (dv.getUint32(48, true) & 1) === 1
  };
  var at = 64;
  o.bones = new Uint16Array(buf, at, 2 * o.b);
  at += 4 * o.b;
  at += 4 * o.n;  // volume
  o.frame = new Uint32Array(buf, at, o.n);
  at += 4 * o.n;
  o.grid = new Float32Array(buf, at, 4 * o.n);
  at += 16 * o.n;
  o.pts = new Int16Array(buf, at, 3 * o.n * o.p);
  return o;
}
function point(m, k, j) {
  var i = 3 * (k * m.p + j);
  if (m.pts[i] === -32768) return null;
  var g = 4 * k, s = m.grid[g + 3];
  return [
    m.grid[g] + s * m.pts[i], m.grid[g + 1] + s * m.pts[i + 1],
    m.grid[g + 2] + s * m.pts[i + 2]
  ];
}
// The turn that faces the performer to the viewer at sample k (hips and
// shoulders, as the still figures are turned), and the window's extent.
function view(m, k) {
  var c = 1, s = 0;
  if (m.canonical) {
    var lh = point(m, k, 10), rh = point(m, k, 14), ls = point(m, k, 4),
        rs = point(m, k, 7);
    if (lh && rh && ls && rs) {
      var hx = rh[0] - lh[0] + rs[0] - ls[0],
          hz = rh[2] - lh[2] + rs[2] - ls[2];
      var len = Math.sqrt(hx * hx + hz * hz);
      if (len > 1e-9) {
        c = -hx / len;
        s = -hz / len;
      }
    }
  }
  var lo = [Infinity, Infinity], hi = [-Infinity, -Infinity], xs = 0, n = 0;
  for (var q = 0; q < m.n; ++q)
    for (var j = 0; j < m.p; ++j) {
      var p = point(m, q, j);
      if (!p) continue;
      var x = p[0] * c + p[2] * s;
      lo[0] = Math.min(lo[0], x);
      hi[0] = Math.max(hi[0], x);
      lo[1] = Math.min(lo[1], p[1]);
      hi[1] = Math.max(hi[1], p[1]);
      xs += x;
      ++n;
    }
  var span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 0.5);
  return {
    c: c,
    s: s,
    scale: 0.85 * Math.min(W, H) / span,
    mid: n ? xs / n : 0,
    bottom: lo[1]
  };
}
function draw(g, m, k, v) {
  g.clearRect(0, 0, W, H);
  function at(p) {
    var x = p[0] * v.c + p[2] * v.s;
    return [
      W / 2 + (x - v.mid) * v.scale, H - 10 - (p[1] - v.bottom) * v.scale
    ];
  }
  g.strokeStyle = '#ddd';
  g.lineWidth = 1;
  g.beginPath();
  g.moveTo(8, H - 10);
  g.lineTo(W - 8, H - 10);
  g.stroke();
  var s = [];
  for (var j = 0; j < m.p; ++j) {
    var q = point(m, k, j);
    s.push(q ? at(q) : null);
  }
  g.lineCap = 'round';
  g.lineWidth = 3;
  for (var i = 0; i < m.b; ++i) {
    var a = s[m.bones[2 * i]], b = s[m.bones[2 * i + 1]],
        to = m.bones[2 * i + 1];
    if (!a || !b) continue;
    g.strokeStyle = !m.canonical ? MID :
        LEFT_J[to]               ? LEFT :
        RIGHT_J[to]              ? RIGHT :
                                   MID;
    g.beginPath();
    g.moveTo(a[0], a[1]);
    g.lineTo(b[0], b[1]);
    g.stroke();
  }
  if (!m.canonical)
    s.forEach(function(q) {
      if (q) {
        g.fillStyle = MID;
        g.beginPath();
        g.arc(q[0], q[1], 2, 0, 7);
        g.fill();
      }
    });
  if (m.canonical && s[HEAD]) {
    g.fillStyle = '#f2c14e';
    g.strokeStyle = MID;
    g.lineWidth = 1.2;
    g.beginPath();
    g.arc(s[HEAD][0], s[HEAD][1], 6, 0, 7);
    g.fill();
    g.stroke();
  }
}

function start(el) {
  var url = el.getAttribute('data-motion');
  var key = Number(el.getAttribute('data-key-frame'));
  var still = el.querySelector('svg');
  fetch(url, {credentials: 'same-origin'})
      .then(function(r) {
        if (!r.ok) throw new Error('HTTP ' + r.status);
        return r.arrayBuffer();
      })
      .then(function(buf) {
        var m = decode(buf);
        if (m.n < 2) return;
        var canvas = document.createElement('canvas');
        canvas.className = 'pose-loop';
        canvas.width = W;
        canvas.height = H;
        canvas.title =
            'the 1.4 s the pose is compared by, around the key-frame';
        var g = canvas.getContext('2d');
        var keyK = 0;
        for (var q = 0; q < m.n; ++q)
          if (Math.abs(m.frame[q] - key) < Math.abs(m.frame[keyK] - key))
            keyK = q;
        var v = view(m, keyK), k = 0, hover = false;
        if (still) still.style.display = 'none';
        el.insertBefore(canvas, el.firstChild);
        el.addEventListener('mouseenter', function() {
          hover = true;
          canvas.style.display = 'none';
          if (still) still.style.display = '';
        });
        el.addEventListener('mouseleave', function() {
          hover = false;
          canvas.style.display = '';
          if (still) still.style.display = 'none';
        });
        function tick() {
          if (!hover) {
            draw(g, m, k, v);
            canvas.setAttribute('data-frame', String(m.frame[k]));
            k = (k + 1) % m.n;
          }
          setTimeout(tick, 1000 / m.rate);
        }
        tick();
      })
      .catch(function(e) {
        el.setAttribute('data-loop-error', String(e && e.message || e));
      });
}
Array.prototype.forEach.call(document.querySelectorAll('[data-motion]'), start);
})();
