// fittsbench live: the participant's page. It draws what the server computes (the ring, the
// active target, the displayed point) and sends the input device's stick position as
// timestamped samples; it never moves the point itself.
"use strict";
(() => {
  const token = document.body.dataset.token;
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const hud = document.getElementById("hud");
  const overlay = document.getElementById("overlay");
  const panel = document.getElementById("panel");

  const S = {
    cfg: null, // the server's config message
    screen: "connecting", // connecting | consent | pause | trial | questionnaire | saving | done | taken | lost
    consent: "", // the scenario's consent text
    answers: {}, // the questionnaire's answers so far (a redraw keeps them)
    progress: null,
    first: false,
    trial: null, // the running trial's message (ring, start)
    frame: null, // the latest display frame
    hand: [0, 0], // stick position [m]
    seq: 0, // input sample number
    pointer: "off", // raw | os | off
    padButton: false,
    padId: "",
    lastPadT: 0,
    lastPadSample: -1,
    lastN: -1, // the last frame drawn (and acknowledged)
    hid: null,
    hidAxes: [0, 0],
    lastPos: new Map(),
    lastEnd: null,
    error: "",
  };
  let ws = null;

  // --- the connection ------------------------------------------------------------------
  function connect() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    ws = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.onopen = () => send({ k: "info", ua: navigator.userAgent, pointer: S.pointer });
    ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
    ws.onclose = (ev) => {
      if (S.screen === "taken" || S.screen === "done") return;
      if (ev.code === 1008) {
        S.screen = "lost";
        render("This page's token is not valid: open the URL the command printed.");
        return;
      }
      S.screen = "lost";
      render("Connection lost: reconnecting ...");
      setTimeout(connect, 1000);
    };
  }

  function send(obj) {
    if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj));
  }

  function onMessage(m) {
    switch (m.k) {
      case "config":
        S.cfg = m;
        break;
      case "screen":
        S.screen = m.screen;
        S.progress = m.progress || null;
        S.consent = m.text || "";
        if (m.screen !== "questionnaire") S.answers = {};
        S.first = !!m.first;
        S.error = "";
        if (S.screen !== "pause" && document.pointerLockElement) document.exitPointerLock();
        render();
        break;
      case "trial":
        startTrial(m);
        break;
      case "f":
        if (S.trial && m.tr === S.trial.tr) S.frame = m;
        break;
      case "end":
        S.lastEnd = m;
        S.trial = null;
        S.frame = null;
        break;
      case "error":
        S.error = m.text;
        render();
        break;
      case "taken":
        S.screen = "taken";
        render();
        break;
    }
  }

  // --- input ---------------------------------------------------------------------------
  function clip(v) {
    const w = S.cfg ? S.cfg.workspace_m : 0.05;
    return Math.max(-w, Math.min(w, v));
  }

  function sample(t) {
    if (!S.trial) return;
    S.seq += 1;
    send({ k: "s", tr: S.trial.tr, s: S.seq, t: t, x: S.hand[0], y: S.hand[1] });
  }

  // Every reading the browser has of the pointer since the last event (getCoalescedEvents:
  // the device's own rate, not the display's), each with the time it was read.
  function pointerMove(e) {
    let dx, dy;
    if (document.pointerLockElement === canvas) {
      dx = e.movementX;
      dy = e.movementY;
    } else {
      const last = S.lastPos.get(e.pointerId);
      S.lastPos.set(e.pointerId, [e.clientX, e.clientY]);
      if (!last) return;
      dx = e.clientX - last[0];
      dy = e.clientY - last[1];
    }
    if (S.screen !== "trial" || !S.trial) return;
    const g = S.cfg.gain * 1e-3; // mm of stick per count -> m
    S.hand = [clip(S.hand[0] + dx * g), clip(S.hand[1] - dy * g)];
    sample(e.timeStamp || performance.now());
  }

  document.addEventListener("pointermove", (e) => {
    if (!S.cfg || S.cfg.device !== "mouse") return;
    const all = e.getCoalescedEvents ? e.getCoalescedEvents() : [];
    for (const c of all.length ? all : [e]) pointerMove(c);
  });

  function deadzone(x, y) {
    const r = Math.hypot(x, y);
    const dz = 0.08;
    if (r < dz) return [0, 0];
    const k = Math.min(1, (r - dz) / (1 - dz)) / r;
    return [x * k, y * k];
  }

  function applyStick(ax, ay, now) {
    // ax: right positive; ay: up positive, both in [-1, 1].
    const w = S.cfg.workspace_m;
    if (S.cfg.stick === "rate") {
      const dt = S.lastPadT ? Math.min(0.05, (now - S.lastPadT) / 1000) : 0;
      const v = S.cfg.gain * w;
      S.hand = [clip(S.hand[0] + ax * v * dt), clip(S.hand[1] + ay * v * dt)];
    } else {
      S.hand = [clip(ax * S.cfg.gain * w), clip(ay * S.cfg.gain * w)];
    }
    S.lastPadT = now;
  }

  function pollGamepad(now) {
    if (!S.cfg || S.cfg.device !== "gamepad" || !navigator.getGamepads) return;
    const pads = navigator.getGamepads() || [];
    let pad = null;
    for (const p of pads) if (p && p.connected !== false) { pad = p; break; }
    if (!pad) {
      if (S.padId) { S.padId = ""; render(); }
      return;
    }
    if (pad.id !== S.padId) {
      S.padId = pad.id;
      send({ k: "info", gamepad: pad.id });
      render();
    }
    const pressed = !!(pad.buttons && pad.buttons[0] && pad.buttons[0].pressed);
    if (pressed && !S.padButton && S.screen === "pause") ready();
    S.padButton = pressed;
    if (S.screen === "trial" && S.trial) {
      const [ax, ay] = deadzone(pad.axes[0] || 0, pad.axes[1] || 0);
      applyStick(ax, -ay, now);
      // position: a new reading when the pad reports one (its timestamp); rate: the stick's
      // integral moves on every frame.
      const t = S.cfg.stick === "rate" || !pad.timestamp ? now : pad.timestamp;
      if (t !== S.lastPadSample) {
        S.lastPadSample = t;
        sample(t);
      }
    }
  }

  // 3Dconnexion devices through WebHID: report 1 holds the translation (x, y, z as signed
  // 16-bit little-endian; some devices append the rotation), report 2 the rotation, report 3
  // the buttons. Full deflection is about 350 counts. Pushing the cap right moves the point
  // right, pushing it away from you moves the point up.
  function parseSpaceMouse(reportId, data) {
    if (reportId === 1 && data.byteLength >= 6) {
      return { x: data.getInt16(0, true) / 350, y: -data.getInt16(2, true) / 350, z: data.getInt16(4, true) / 350 };
    }
    if (reportId === 3 && data.byteLength >= 1) return { buttons: data.getUint8(0) };
    return null;
  }

  function onHidReport(e) {
    const r = parseSpaceMouse(e.reportId, e.data);
    if (!r) return;
    if (r.buttons !== undefined) {
      if (r.buttons & 1 && S.screen === "pause") ready();
      return;
    }
    S.hidAxes = [Math.max(-1, Math.min(1, r.x)), Math.max(-1, Math.min(1, r.y))];
    if (S.screen === "trial" && S.trial) {
      applyStick(S.hidAxes[0], S.hidAxes[1], performance.now());
      sample(e.timeStamp || performance.now());
    }
  }

  async function connectHid() {
    if (!navigator.hid) {
      S.error = "This browser has no WebHID (Chrome or Edge are needed for a 3-D mouse).";
      render();
      return;
    }
    try {
      const devices = await navigator.hid.requestDevice({
        filters: [{ vendorId: 0x256f }, { vendorId: 0x046d }],
      });
      if (!devices.length) return;
      const dev = devices[0];
      if (!dev.opened) await dev.open();
      dev.addEventListener("inputreport", onHidReport);
      S.hid = dev;
      send({ k: "info", hid: dev.productName });
      render();
    } catch (err) {
      S.error = "Could not open the 3-D mouse: " + err;
      render();
    }
  }

  function lockPointer() {
    if (!S.cfg || S.cfg.device !== "mouse" || document.pointerLockElement === canvas) return;
    const fallback = () => {
      try {
        const p = canvas.requestPointerLock();
        if (p && p.catch) p.catch(() => {});
        S.pointer = "os";
      } catch (err) {
        S.pointer = "off";
      }
    };
    try {
      const p = canvas.requestPointerLock({ unadjustedMovement: true });
      S.pointer = "raw";
      if (p && p.catch) p.catch(fallback);
    } catch (err) {
      fallback();
    }
  }

  document.addEventListener("pointerlockchange", () => {
    if (document.pointerLockElement !== canvas) S.pointer = "off";
    send({ k: "info", pointer: S.pointer });
    if (S.screen !== "trial") render();
  });

  function ready() {
    if (S.screen !== "pause") return;
    lockPointer();
    send({ k: "ready" });
  }

  document.addEventListener("keydown", (e) => {
    if ((e.code === "Space" || e.code === "Enter") && S.screen === "pause") {
      e.preventDefault();
      ready();
    }
  });
  canvas.addEventListener("click", () => {
    if (S.screen === "trial") lockPointer();
  });

  function startTrial(m) {
    S.trial = m;
    S.frame = { x: m.start[0], y: m.start[1], a: m.order[1], s: -1, n: -1, tp: -1 };
    S.hand = m.start_hand.slice();
    S.lastPadT = 0;
    S.lastPadSample = -1;
    S.lastN = -1;
    S.screen = "trial";
    render();
    sample(performance.now());
  }

  // --- drawing -------------------------------------------------------------------------
  function resize() {
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(window.innerWidth * dpr);
    canvas.height = Math.round(window.innerHeight * dpr);
  }
  window.addEventListener("resize", resize);
  resize();

  function draw(now) {
    const w = canvas.width, h = canvas.height;
    ctx.fillStyle = "#111418";
    ctx.fillRect(0, 0, w, h);
    const t = S.trial;
    if (!t || !S.cfg) return;
    const k = (0.45 * Math.min(w, h)) / S.cfg.extent_m; // px per metre
    const cx = w / 2, cy = h / 2;
    const px = (p) => [cx + p[0] * k, cy - p[1] * k];
    const f = S.frame;
    const rad = 0.5 * t.width * k;
    t.targets.forEach((p, i) => {
      const [x, y] = px(p);
      ctx.beginPath();
      ctx.arc(x, y, rad, 0, 2 * Math.PI);
      if (f && i === f.a) {
        ctx.fillStyle = "#2ea043";
        ctx.fill();
      } else {
        ctx.strokeStyle = "#56606b";
        ctx.lineWidth = Math.max(1, k * 0.0015);
        ctx.stroke();
      }
    });
    if (f) drawArm(f, t, w, h);
    if (f) {
      const [x, y] = px([f.x, f.y]);
      ctx.beginPath();
      ctx.arc(x, y, Math.max(4, 0.0035 * k), 0, 2 * Math.PI);
      ctx.fillStyle = "#f0f6fc";
      ctx.fill();
      if (f.n > S.lastN) {
        // drawn: the acknowledgement the server paces its frames by, with the latency from
        // the instant the server reconstructed the stick at to this frame
        send({ k: "lat", tr: t.tr, s: f.s, n: f.n, ms: f.tp >= 0 ? now - f.tp : -1 });
        S.lastN = f.n;
      }
    }
  }

  // The arm beside the ring: its links projected onto the ring plane (the server's forward
  // kinematics), with the ring and the displayed point, in an inset scaled to fit.
  function drawArm(f, t, w, h) {
    const pts = f.arm;
    if (!pts || pts.length < 2) return;
    const size = Math.round(0.32 * Math.min(w, h));
    const x0 = Math.round(0.02 * w), y0 = h - size - Math.round(0.02 * h);
    const ringR = Math.max(...t.targets.map((p) => Math.hypot(p[0], p[1]))) + t.width / 2;
    const all = pts.concat([[-ringR, -ringR], [ringR, ringR]]);
    const xs = all.map((p) => p[0]), ys = all.map((p) => p[1]);
    const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) || 1;
    const k = (0.86 * size) / span;
    const mx = (Math.max(...xs) + Math.min(...xs)) / 2, my = (Math.max(...ys) + Math.min(...ys)) / 2;
    const px = (p) => [x0 + size / 2 + (p[0] - mx) * k, y0 + size / 2 - (p[1] - my) * k];
    ctx.fillStyle = "rgba(255, 255, 255, 0.04)";
    ctx.fillRect(x0, y0, size, size);
    const [cx, cy] = px([0, 0]);
    ctx.beginPath();
    ctx.arc(cx, cy, ringR * k, 0, 2 * Math.PI);
    ctx.strokeStyle = "#3d444d";
    ctx.lineWidth = 1;
    ctx.stroke();
    ctx.beginPath();
    pts.forEach((p, i) => { const [x, y] = px(p); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
    ctx.strokeStyle = "#8b949e";
    ctx.lineWidth = Math.max(2, 0.03 * size);
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    ctx.stroke();
    ctx.fillStyle = "#c9d1d9";
    for (const p of pts) {
      const [x, y] = px(p);
      ctx.beginPath();
      ctx.arc(x, y, Math.max(2, 0.012 * size), 0, 2 * Math.PI);
      ctx.fill();
    }
    const [sx, sy] = px([f.x, f.y]);
    ctx.beginPath();
    ctx.arc(sx, sy, Math.max(2, 0.015 * size), 0, 2 * Math.PI);
    ctx.fillStyle = "#f0f6fc";
    ctx.fill();
  }

  function loop() {
    const now = performance.now();
    pollGamepad(now);
    if (S.screen === "trial" && S.trial && S.hid && S.cfg.device === "spacemouse") {
      applyStick(S.hidAxes[0], S.hidAxes[1], now);
      sample(now);
    }
    draw(performance.now());
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);

  // --- screens -------------------------------------------------------------------------
  function esc(s) {
    return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
  }

  function deviceLines() {
    const c = S.cfg;
    if (!c) return "";
    if (c.device === "mouse") {
      const lock = { raw: "captured (raw counts)", os: "captured (with the system's pointer acceleration)", off: "not captured yet: it is captured when you start" }[S.pointer];
      return `<p>Move the <b>mouse</b>; the white point follows the robot. Mouse: ${esc(lock)}. Press Esc to release it.</p>`;
    }
    if (c.device === "gamepad") {
      const pad = S.padId ? `connected: ${esc(S.padId)}` : "not seen yet: press a button on it";
      const mode = c.stick === "rate" ? "the stick sets the speed" : "the stick sets the position";
      return `<p>Use the <b>left stick</b> of the gamepad (${mode}). Gamepad ${pad}. Button A starts a trial.</p>`;
    }
    const hid = S.hid ? `connected: ${esc(S.hid.productName)}` : "not connected";
    return `<p>Push the <b>3-D mouse</b>'s cap (right/left, away/toward you). 3-D mouse ${hid}.</p>` +
      (S.hid ? "" : `<button id="hidbtn" class="secondary">Connect the 3-D mouse</button>`);
  }

  // What the participant is told about the last trial: no failure reasons, no settings (those
  // are for the experimenter's console).
  function lastTrialWords(end) {
    if (end.status === "ok") return "done";
    return String(end.reason || "").startsWith("timeout") ? "the time ran out" : "it stopped early";
  }

  function paragraphs(text) {
    return String(text).split(/\n\s*\n/).map((p) => `<p>${esc(p.trim())}</p>`).join("");
  }

  function render(message) {
    const c = S.cfg;
    const pr = S.progress;
    hud.textContent = pr ? `condition ${pr.condition} of ${pr.conditions} · ${pr.what}` : "";
    if (S.screen === "trial") {
      overlay.classList.add("hidden");
      return;
    }
    overlay.classList.remove("hidden");
    let body = "";
    const err = S.error ? `<p class="error">${esc(S.error)}</p>` : "";
    if (message) {
      body = `<h1>fittsbench live</h1><p>${esc(message)}</p>`;
    } else if (S.screen === "pause" && pr) {
      const own = c && c.instructions ? paragraphs(c.instructions) : "";
      const intro = !S.first
        ? ""
        : own || `<p>Move the white point into the <b>green target</b>. When it is inside, the next target turns green. Go as fast and as accurately as you can. The robot may help you.</p>`;
      const last = S.lastEnd ? `<p class="muted">Last trial: ${lastTrialWords(S.lastEnd)}.</p>` : "";
      const title = pr.kind === "practice" ? "Practice" : "Ready?";
      body = `<h1>${title}</h1><p>Condition ${pr.condition} of ${pr.conditions}: ${esc(pr.what)}.</p>${intro}${last}${deviceLines()}` +
        `<p class="big">Press <b>Space</b> to start.</p><button id="start">Start</button>`;
    } else if (S.screen === "questionnaire" && c) {
      body = questionnaire(c.questionnaire, pr);
    } else if (S.screen === "consent") {
      body = `<h1>Before we start</h1>${paragraphs(S.consent)}<button id="agree">I agree</button>`;
    } else if (S.screen === "saving") {
      body = `<h1>One moment</h1><p>Saving the session. Please keep this tab open.</p>`;
    } else if (S.screen === "done") {
      body = `<h1>Thank you</h1><p>The session is complete. You may close this tab.</p>`;
    } else if (S.screen === "taken") {
      body = `<h1>Opened elsewhere</h1><p>This session continues in another tab or window.</p>`;
    } else {
      body = `<h1>Connecting ...</h1>`;
    }
    panel.innerHTML = body + err;
    const agree = document.getElementById("agree");
    if (agree) agree.addEventListener("click", () => { agree.disabled = true; send({ k: "consent" }); });
    const start = document.getElementById("start");
    if (start) start.addEventListener("click", ready);
    const hidbtn = document.getElementById("hidbtn");
    if (hidbtn) hidbtn.addEventListener("click", connectHid);
    const form = document.getElementById("qform");
    if (form) wireForm(form);
  }

  function questionnaire(sections, pr) {
    let html = `<h1>Questions</h1><p>About condition ${pr ? pr.condition : ""} you just finished. Move every slider.</p><form id="qform">`;
    for (const s of sections) {
      html += `<h2>${esc(s.title)}</h2>` + (s.note ? `<p class="muted">${esc(s.note)}</p>` : "");
      for (const it of s.items) {
        const mid = Math.round((it.low + it.high) / 2);
        html += `<div class="item untouched" data-col="${esc(it.column)}"><div class="q"><b>${esc(it.title)}${it.question ? "." : ""}</b> ${esc(it.question)}</div>` +
          `<div class="scale"><span>${esc(it.low_anchor)}</span><input type="range" name="${esc(it.column)}" min="${it.low}" max="${it.high}" step="1" value="${mid}">` +
          `<span class="hi">${esc(it.high_anchor)}</span><output>–</output></div></div>`;
      }
    }
    html += `<button id="submit" type="submit" disabled>Submit</button></form>`;
    return html;
  }

  function wireForm(form) {
    const submit = document.getElementById("submit");
    const items = Array.from(form.querySelectorAll(".item"));
    const check = () => { submit.disabled = items.some((el) => el.classList.contains("untouched")); };
    for (const el of items) {
      const input = el.querySelector("input");
      const out = el.querySelector("output");
      const touch = () => {
        el.classList.remove("untouched");
        out.textContent = input.value;
        S.answers[el.dataset.col] = input.value; // kept across redraws
        check();
      };
      input.addEventListener("input", touch);
      input.addEventListener("change", touch);
      // a click or a key on the slider answers it, the midpoint it starts at included
      input.addEventListener("pointerup", touch);
      input.addEventListener("keyup", touch);
      const kept = S.answers[el.dataset.col];
      if (kept !== undefined) {
        input.value = kept;
        touch();
      }
    }
    form.addEventListener("submit", (e) => {
      e.preventDefault();
      const values = {};
      for (const el of items) values[el.dataset.col] = Number(el.querySelector("input").value);
      submit.disabled = true;
      send({ k: "answers", values: values });
    });
  }

  // --- for tests and the curious ---------------------------------------------------------
  window.fittsLive = {
    state: S,
    parseSpaceMouse: parseSpaceMouse,
    lastTrialWords: lastTrialWords,
    redraw: () => render(),
    view() {
      const t = S.trial, f = S.frame;
      const active = t && f ? t.targets[f.a] : null;
      return {
        screen: S.screen,
        tr: t ? t.tr : null,
        hand: S.hand.slice(),
        point: f ? [f.x, f.y] : null,
        active: f ? f.a : null,
        target: active,
        arm: f && f.arm ? f.arm.length : 0,
        input_scale: S.cfg ? S.cfg.input_scale : null,
        workspace_m: S.cfg ? S.cfg.workspace_m : null,
        gain: S.cfg ? S.cfg.gain : null,
        pointer: S.pointer,
        connected: !!(ws && ws.readyState === 1),
      };
    },
  };

  connect();
})();
