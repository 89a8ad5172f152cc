// horizon live view: reads the binary frames of /ws (docs/view.md, "Wire format") and draws them.
'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  const S = { hello: null, frames: 0, ticks: [], latency: null, lastFrame: null };
  const WINDOW_S = 10;
  const F = { replay: 1, armed: 2, camera: 4, hasUart: 8, uartUp: 16, stopping: 32, locked: 64, measValid: 128,
    refValid: 256, refTruth: 512, gate: 1024, peakAccepted: 2048, motors: 4096 };
  const TF = { measValid: 1, locked: 2, refValid: 4, armed: 8, hasDuty: 16 };
  const fmt = (v, d) => (v === null || Number.isNaN(v) ? '—' : v.toFixed(d));
  const big = (v) => (v >= 1e6 ? (v / 1e6).toFixed(2) + ' M' : v >= 1e4 ? (v / 1e3).toFixed(1) + ' k' : String(Math.round(v)));

  function connect() {
    const ws = new WebSocket('ws://' + location.host + '/ws');
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { $('conn').textContent = 'live'; $('conn').className = 'good'; };
    ws.onclose = (e) => {
      $('conn').textContent = 'disconnected' + (e.reason ? ': ' + e.reason : ' (code ' + e.code + ')') + ' — retrying';
      $('conn').className = 'bad';
      document.body.dataset.closeReason = e.reason || String(e.code);
      setTimeout(connect, 2000);
    };
    ws.onmessage = (m) => {
      if (typeof m.data === 'string') { onHello(JSON.parse(m.data)); return; }
      try { onFrame(new DataView(m.data)); } catch (err) { console.error('bad frame', err); }
    };
  }

  function onHello(h) {
    if (h.type !== 'hello') return;
    S.hello = h;
    $('source').textContent = h.source + ' · ' + h.camera + ' · ' + h.width + '×' + h.height;
    const ev = $('events');
    const scale = Math.max(1, Math.min(4, Math.floor(480 / h.width)));
    ev.width = h.width * scale; ev.height = h.height * scale;
    S.evScale = scale;
    S.evImage = new ImageData(h.width, h.height);
    S.evCanvas = document.createElement('canvas');
    S.evCanvas.width = h.width; S.evCanvas.height = h.height;
    const tb = document.querySelector('#latency tbody');
    tb.innerHTML = '';
    S.latRows = [];
    const order = [h.latency_rows.length - 1].concat([...Array(h.latency_rows.length - 1).keys()]);
    for (const r of order) {
      const tr = document.createElement('tr');
      tr.dataset.stage = h.latency_rows[r];
      if (r === h.latency_rows.length - 1) tr.className = 'e2e';
      tr.innerHTML = '<td>' + (r === h.latency_rows.length - 1 ? 'USB arrival → motor command' : h.latency_rows[r]) +
        '</td><td class="rate">—</td><td class="p50">—</td><td class="p99">—</td><td class="max">—</td><td><canvas width="240" height="22"></canvas></td>';
      tb.appendChild(tr);
      S.latRows[r] = tr;
    }
  }

  function onFrame(dv) {
    let o = 0;
    const u8 = () => dv.getUint8(o++);
    const u16 = () => { const v = dv.getUint16(o, true); o += 2; return v; };
    const u32 = () => { const v = dv.getUint32(o, true); o += 4; return v; };
    const f32 = () => { const v = dv.getFloat32(o, true); o += 4; return v; };
    const f64 = () => { const v = dv.getFloat64(o, true); o += 8; return v; };
    const i64 = () => { const v = Number(dv.getBigInt64(o, true)); o += 8; return v; };
    if (u32() !== 0x31565A48) throw new Error('magic');
    if (u16() !== 1) throw new Error('version');
    const sections = u16();
    const f = { seq: u32(), hostS: f64(), tUs: i64(), flags: u32() };
    f.est = f32(); f.rate = f32(); f.meas = f32(); f.ref = f32(); f.err = f32(); f.duty = [f32(), f32()];
    f.votes = u32(); f.window = u32();
    const names = ['packets', 'events', 'deviceDrops', 'violations', 'shedTransfers', 'shedEvents', 'disconnects', 'ticks',
      'missed', 'estDrops', 'sinkDrops', 'commands', 'published', 'replaced', 'framesSent', 'framesDropped', 'bytesSent',
      'refused'];
    f.c = {};
    for (const n of names) f.c[n] = f64();
    f.eventRate = f32(); f.snapRate = f32(); f.bytesRate = f32(); f.viewers = u32();
    if (sections & 1) {
      const w = u16(), h = u16();
      f.ev = { w, h, spanMs: f32(), nOn: u32(), nOff: u32() };
      const ib = u8(); u8();
      const n = f.ev.nOn + f.ev.nOff;
      const idx = new Uint32Array(n);
      for (let i = 0; i < n; i++) idx[i] = ib === 4 ? u32() : u16();
      f.ev.idx = idx;
    }
    if (sections & 2) {
      const nt = u16(), nr = u16();
      f.h = { nt, nr, max: u16(), minVotes: u16(), peakT: u16(), peakR: u16(), peakVotes: u16(), gateC: u16(), gateH: u16() };
      u16();
      f.h.cells = new Uint8Array(dv.buffer, dv.byteOffset + o, nt * nr);
      o += nt * nr;
    }
    if (sections & 4) {
      const n = u32();
      for (let i = 0; i < n; i++) {
        S.ticks.push({ index: u32(), tCam: f64(), host: f32(), est: f32(), rate: f32(), ref: f32(), d0: f32(), d1: f32(), flags: u8() });
      }
      const newest = S.ticks.length ? S.ticks[S.ticks.length - 1].host : 0;
      let drop = 0;
      while (drop < S.ticks.length && newest - S.ticks[drop].host > WINDOW_S) drop++;
      if (drop) S.ticks.splice(0, drop);
    }
    if (sections & 8) {
      const rows = u8(); u8();
      const bins = u16();
      const win = f32();
      const L = { windowS: win, rows: [] };
      for (let r = 0; r < rows; r++) {
        const row = { count: u32(), total: f64(), p50: f32(), p99: f32(), max: f32(), bins: new Uint16Array(bins) };
        for (let b = 0; b < bins; b++) row.bins[b] = u16();
        L.rows.push(row);
      }
      S.latency = L;
    }
    S.frames++;
    S.lastFrame = f;
    document.body.dataset.frames = String(S.frames);
    if (!S.hello) return;
    drawStatus(f);
    if (f.ev) drawEvents(f);
    if (f.h) drawHough(f);
    drawCharts();
    if (sections & 8) drawLatency();
  }

  function drawStatus(f) {
    $('t-host').textContent = f.hostS.toFixed(2);
    $('t-cam').textContent = (f.tUs / 1e6).toFixed(3);
    $('tick-t-us').textContent = String(f.tUs);
    $('est-angle-deg').textContent = fmt(f.est, 3);
    $('ref-angle-deg').textContent = fmt(f.ref, 3);
    $('ref-kind').textContent = f.flags & F.refValid ? (f.flags & F.refTruth ? 'truth' : 'encoder') : 'none';
    $('err-deg').textContent = fmt(f.err, 3);
    $('rate-dps').textContent = fmt(f.rate, 1);
    $('meas').textContent = f.flags & F.measValid ? fmt(f.meas, 2) + '°' : 'none this tick';
    $('votes').textContent = String(f.votes);
    $('window').textContent = String(f.window);
    $('duties').textContent = f.flags & F.motors ? f.duty[0].toFixed(3) + ' / ' + f.duty[1].toFixed(3) : 'no motors (replay)';
    $('locked').textContent = f.flags & F.locked ? 'yes' : 'no';
    const pill = (id, text, cls) => { $(id).textContent = text; $(id).className = 'pill ' + cls; };
    if (f.flags & F.motors) pill('armed', f.flags & F.armed ? 'ARMED' : 'disarmed', f.flags & F.armed ? 'warn' : '');
    else pill('armed', 'no motors', '');
    pill('camera-state', 'camera ' + S.hello.camera + (f.flags & F.camera ? ' streaming' : ' NOT CONNECTED'), f.flags & F.camera ? 'good' : 'bad');
    if (f.flags & F.hasUart) pill('uart-state', f.flags & F.uartUp ? 'uart up' : 'UART DOWN', f.flags & F.uartUp ? 'good' : 'bad');
    else pill('uart-state', 'no uart', '');
    const c = f.c;
    $('event-rate').textContent = big(f.eventRate);
    $('events-total').textContent = big(c.events);
    $('drops').textContent = c.deviceDrops + ' / ' + c.estDrops + ' / ' + c.sinkDrops;
    $('shed').textContent = c.shedTransfers + ' (' + c.shedEvents + ')';
    $('missed').textContent = String(c.missed);
    $('ticks').textContent = c.ticks + ' / ' + c.commands;
    $('violations').textContent = String(c.violations);
    $('disconnects').textContent = String(c.disconnects);
    $('snapshots').textContent = c.published + ' (' + f.snapRate.toFixed(1) + '/s, ' + c.replaced + ' replaced)';
    $('frames').textContent = c.framesSent + ' / ' + c.framesDropped;
    $('bytes-rate').textContent = (f.bytesRate / 1e3).toFixed(1) + ' kB/s (' + (c.bytesSent / 1e6).toFixed(2) + ' MB)';
    $('viewers').textContent = f.viewers + ' / ' + c.refused;
  }

  // The line u·cos θ + v·sin θ = ρ (centred coordinates, v up) drawn at angle β through its foot point.
  function drawLine(ctx, h, rhoPx, thetaRad, betaRad, scale, color) {
    const cx = (h.w - 1) / 2, cy = (h.h - 1) / 2;
    const u0 = rhoPx * Math.cos(thetaRad), v0 = rhoPx * Math.sin(thetaRad);
    const L = Math.hypot(h.w, h.h);
    const du = Math.cos(betaRad) * L, dv = Math.sin(betaRad) * L;
    const X = (u) => (u + cx + 0.5) * scale, Y = (v) => (cy - v + 0.5) * scale;
    ctx.strokeStyle = color; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(X(u0 - du), Y(v0 - dv)); ctx.lineTo(X(u0 + du), Y(v0 + dv)); ctx.stroke();
  }

  function drawEvents(f) {
    const e = f.ev, img = S.evImage;
    if (!img || img.width !== e.w) return;
    const d = img.data;
    for (let i = 0; i < d.length; i += 4) { d[i] = 11; d[i + 1] = 13; d[i + 2] = 16; d[i + 3] = 255; }
    for (let i = 0; i < e.idx.length; i++) {
      const p = e.idx[i] * 4;
      if (i < e.nOn) { d[p] = 43; d[p + 1] = 140; d[p + 2] = 255; } else { d[p] = 255; d[p + 1] = 107; d[p + 2] = 61; }
    }
    S.evCanvas.getContext('2d').putImageData(img, 0, 0);
    const c = $('events'), ctx = c.getContext('2d');
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(S.evCanvas, 0, 0, c.width, c.height);
    $('ev-count').textContent = String(e.idx.length);
    $('ev-span').textContent = e.spanMs.toFixed(1);
    if (f.h && f.flags & F.locked) {
      const hs = S.hello;
      const thetaP = f.h.peakT * hs.theta_step_deg * Math.PI / 180;
      const rho = hs.rho0_px + f.h.peakR * hs.rho_step_px;
      drawLine(ctx, e, rho, thetaP, -f.est * Math.PI / 180, S.evScale, '#7CFC00');
      if (f.flags & F.refValid) drawLine(ctx, e, rho, thetaP, -f.ref * Math.PI / 180, S.evScale, '#ff4fd8');
    }
  }

  function heat(t) {  // 0..1 → dark blue … yellow
    const r = Math.min(255, Math.max(0, 255 * (1.6 * t - 0.2)));
    const g = Math.min(255, Math.max(0, 255 * (1.4 * t * t)));
    const b = Math.min(255, Math.max(0, 255 * (0.35 + 0.9 * t - 1.3 * t * t)));
    return [r, g, b];
  }

  function drawHough(f) {
    const h = f.h, c = $('hough'), ctx = c.getContext('2d');
    const cw = c.width / h.nt, ch = c.height / h.nr;
    ctx.fillStyle = '#0b0d10'; ctx.fillRect(0, 0, c.width, c.height);
    const thr = h.max > 0 ? (h.minVotes * 255) / h.max : 256;
    for (let k = 0; k < h.nt; k++) {
      for (let r = 0; r < h.nr; r++) {
        const v = h.cells[k * h.nr + r];
        if (v === 0) continue;
        const [R, G, B] = heat(v / 255);
        ctx.fillStyle = 'rgb(' + R + ',' + G + ',' + B + ')';
        ctx.fillRect(k * cw, r * ch, Math.ceil(cw), Math.ceil(ch));
        if (v >= thr) { ctx.strokeStyle = '#7CFC00'; ctx.lineWidth = 1; ctx.strokeRect(k * cw + 0.5, r * ch + 0.5, cw - 1, ch - 1); }
      }
    }
    if (f.flags & F.gate) {
      ctx.fillStyle = 'rgba(120,200,255,0.18)';
      for (let d = -h.gateH; d <= h.gateH; d++) {
        const k = ((h.gateC + d) % h.nt + h.nt) % h.nt;
        ctx.fillRect(k * cw, 0, cw, c.height);
      }
    }
    ctx.strokeStyle = '#fff'; ctx.lineWidth = 2;
    ctx.strokeRect(h.peakT * cw - 2, h.peakR * ch - 2, cw + 4, ch + 4);
    const hs = S.hello;
    $('hough-max').textContent = String(h.max);
    $('hough-thr').textContent = String(h.minVotes);
    $('hough-peak').textContent = h.peakVotes + (f.flags & F.peakAccepted ? ' (accepted)' : ' (below threshold)');
    $('hough-theta').textContent = (h.peakT * hs.theta_step_deg).toFixed(1);
    $('hough-rho').textContent = (hs.rho0_px + h.peakR * hs.rho_step_px).toFixed(1);
    $('hough-gate').textContent = f.flags & F.gate ? '±' + h.gateH + ' columns' : 'off (global search)';
  }

  function drawCharts() {
    const c = $('charts'), ctx = c.getContext('2d');
    ctx.fillStyle = '#0b0d10'; ctx.fillRect(0, 0, c.width, c.height);
    const T = S.ticks;
    if (T.length < 2) return;
    const t1 = T[T.length - 1].host, t0 = t1 - WINDOW_S;
    const left = 60, right = c.width - 10;
    const X = (t) => left + ((t - t0) / WINDOW_S) * (right - left);
    const charts = [
      { name: 'angle °', series: [{ get: (s) => s.est, color: '#7CFC00' }, { get: (s) => (s.flags & TF.refValid ? s.ref : NaN), color: '#ff4fd8' }] },
      { name: 'error °', series: [{ get: (s) => (s.flags & TF.refValid && s.flags & TF.locked ? wrap(s.est - s.ref) : NaN), color: '#ffd166' }] },
      { name: 'rate °/s', series: [{ get: (s) => s.rate, color: '#4fc3f7' }] },
      { name: 'duty', series: [{ get: (s) => (s.flags & TF.hasDuty ? s.d0 : NaN), color: '#ff8a65' }, { get: (s) => (s.flags & TF.hasDuty ? s.d1 : NaN), color: '#ba68c8' }] },
      { name: 'valid / locked', bands: [{ get: (s) => s.flags & TF.measValid, color: '#66bb6a' }, { get: (s) => s.flags & TF.locked, color: '#29b6f6' }] },
    ];
    const rowH = c.height / charts.length;
    const step = Math.max(1, Math.floor(T.length / (right - left) / 2));
    charts.forEach((ch, i) => {
      const y0 = i * rowH + 4, y1 = (i + 1) * rowH - 6;
      ctx.strokeStyle = '#262d36'; ctx.strokeRect(left, y0, right - left, y1 - y0);
      ctx.fillStyle = '#8fa1b3'; ctx.font = '11px sans-serif'; ctx.fillText(ch.name, 4, y0 + 12);
      if (ch.bands) {
        ch.bands.forEach((b, j) => {
          const bh = (y1 - y0) / 2 - 2, by = y0 + j * (bh + 4) + 1;
          ctx.fillStyle = b.color;
          for (let k = 0; k < T.length; k += step) if (b.get(T[k])) ctx.fillRect(X(T[k].host), by, Math.max(1, (right - left) / (WINDOW_S * 1000) * step), bh);
        });
        return;
      }
      let lo = Infinity, hi = -Infinity;
      for (const s of ch.series) for (let k = 0; k < T.length; k += step) { const v = s.get(T[k]); if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
      if (!Number.isFinite(lo)) { ctx.fillText('—', left + 6, y0 + 14); return; }
      if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
      const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
      const Y = (v) => y1 - ((v - lo) / (hi - lo)) * (y1 - y0);
      ctx.fillStyle = '#5a6673'; ctx.fillText(hi.toFixed(1), 4, y0 + 26); ctx.fillText(lo.toFixed(1), 4, y1 - 2);
      for (const s of ch.series) {
        ctx.strokeStyle = s.color; ctx.lineWidth = 1.2; ctx.beginPath();
        let pen = false;
        for (let k = 0; k < T.length; k += step) {
          const v = s.get(T[k]);
          if (!Number.isFinite(v)) { pen = false; continue; }
          if (pen) ctx.lineTo(X(T[k].host), Y(v)); else { ctx.moveTo(X(T[k].host), Y(v)); pen = true; }
        }
        ctx.stroke();
      }
    });
  }
  function wrap(d) { d = ((d + 180) % 360 + 360) % 360; return d - 180; }

  function drawLatency() {
    const L = S.latency;
    if (!L || !S.latRows) return;
    $('lat-window').textContent = L.windowS.toFixed(1);
    L.rows.forEach((row, r) => {
      const tr = S.latRows[r];
      if (!tr) return;
      const us = (ns) => (ns / 1e3).toFixed(ns < 1e4 ? 2 : 1);
      tr.className = (r === L.rows.length - 1 ? 'e2e' : '') + (row.count === 0 ? ' empty' : '');
      tr.querySelector('.rate').textContent = row.count ? (row.count / Math.max(L.windowS, 1e-3)).toFixed(0) : '—';
      tr.querySelector('.p50').textContent = row.count ? us(row.p50) : '—';
      tr.querySelector('.p99').textContent = row.count ? us(row.p99) : '—';
      tr.querySelector('.max').textContent = row.count ? us(row.max) : '—';
      const c = tr.querySelector('canvas'), ctx = c.getContext('2d');
      ctx.fillStyle = '#0b0d10'; ctx.fillRect(0, 0, c.width, c.height);
      let m = 0;
      for (const v of row.bins) m = Math.max(m, v);
      if (!m) return;
      const w = c.width / row.bins.length;
      ctx.fillStyle = r === L.rows.length - 1 ? '#ffd166' : '#4fc3f7';
      row.bins.forEach((v, b) => { if (v) { const hh = Math.max(1, (Math.log1p(v) / Math.log1p(m)) * (c.height - 2)); ctx.fillRect(b * w, c.height - hh, Math.max(1, w - 0.5), hh); } });
      // 1 µs, 10 µs, 100 µs, 1 ms ticks: bin of x ns = 1 + 4·(log2 x − 6)
      ctx.fillStyle = '#5a6673';
      for (const x of [1e3, 1e4, 1e5, 1e6]) ctx.fillRect((1 + 4 * (Math.log2(x) - 6)) * w, 0, 1, 4);
    });
  }

  connect();
})();
