// servolab studio's page. It does no control math: it sends the controller (and a dragged
// root's new place, read off the root locus through the axis transform the server sent) and
// shows what the server computed and drew.
'use strict';

const $ = (id) => document.getElementById(id);
const studio = {
  // 'tf' (Part I) or 'ss' (Part II, studio-ss.js).
  mode: 'tf',
  ss,
  controller: null,
  history: [],
  future: [],
  seq: 0,
  inflight: null,
  designs: [],
  timings: [],
  // Of each timing, the part until the answer was parsed (the server's part and the transfer).
  answerTimings: [],
  evaluations: 0,
  // The last design placed or loaded, which a save names when the controller is still that one
  // (the server checks it).
  claim: { kind: 'by_hand' },
  // The SVG each panel shows, so an unchanged panel is not parsed and laid out again.
  shown: {},
  gainBase: null,
  last: null,
};
window.studio = studio;

function setStatus(text, isError) {
  $('status').textContent = text;
  $('status').className = isError ? 'error' : '';
}

async function post(path, body, signal) {
  const response = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
    signal,
  });
  const answer = await response.json();
  if (!response.ok) throw new Error(answer.error || response.statusText);
  return answer;
}

function rigRequest() {
  return {
    enabled: $('rig-on').checked,
    vary: Number($('vary').value),
    seed: Math.max(0, Math.floor(Number($('seed').value) || 0)),
  };
}

// Evaluates `controller` (after `move`), dropping any older request still in flight.
// `record`: whether the shown controller goes on the undo stack first.
function evaluate(controller, move, record) {
  return evaluateAt('/api/evaluate', { controller, move }, () => {
    if (record && studio.controller) {
      studio.history.push(studio.controller);
      studio.future = [];
    }
  }, show);
}

// Posts `body` with a new sequence number and the rig to `path`, dropping any older request
// still in flight (Part I's and Part II's share the numbers: the newest wins); on the answer,
// `before()` (the undo stack) and `showAnswer(answer)`, then the timing of the whole.
async function evaluateAt(path, body, before, showAnswer) {
  const seq = ++studio.seq;
  const started = performance.now();
  if (studio.inflight) studio.inflight.abort();
  const abort = new AbortController();
  studio.inflight = abort;
  try {
    const answer = await post(path, Object.assign({ seq, rig: rigRequest() }, body), abort.signal);
    if (answer.superseded || seq !== studio.seq) return;
    const answered = performance.now() - started;
    before();
    showAnswer(answer);
    await new Promise((resolve) => requestAnimationFrame(() => resolve()));
    studio.timings.push(performance.now() - started);
    studio.answerTimings.push(answered);
    studio.evaluations += 1;
    document.body.dataset.evaluations = String(studio.evaluations);
    setStatus('', false);
  } catch (error) {
    if (error.name === 'AbortError') return;
    setStatus(error.message, true);
    document.body.dataset.errors = String(Number(document.body.dataset.errors || 0) + 1);
  } finally {
    if (studio.inflight === abort) studio.inflight = null;
  }
}

function number(value, digits) {
  return value === null || value === undefined ? '—' : Number(value).toPrecision(digits);
}

function setFigure(id, value, digits) {
  $(id).textContent = number(value, digits);
  $(id).dataset.value = value === null || value === undefined ? '' : String(value);
}

function show(e) {
  studio.controller = e.controller;
  studio.last = e;
  setFigure('rms-model', e.headline.rms_model_counts, 4);
  setFigure('rms-rig', e.headline.rms_rig_counts, 4);
  setFigure('gm', e.headline.gain_margin_db, 4);
  setFigure('pm', e.headline.phase_margin_deg, 4);
  setFigure('ms', e.headline.sensitivity_peak, 4);
  $('stable').textContent = e.headline.closed_loop_stable ? 'closed loop stable' : 'closed loop UNSTABLE';
  $('stable').className = e.headline.closed_loop_stable ? '' : 'unstable';
  $('tf').textContent = 'D(z) = ' + e.transfer_function;
  $('rig-words').textContent = 'Rig: ' + e.rig + '.';
  showMisses(e.misses);
  showTable(e.table);
  showParameters(e);
  $('form').value = e.controller.kind;
  for (const name of ['bode', 'step', 'run']) showPanels(name, e.panels[name], null, e);
  showPanels('root-locus', e.panels.root_locus, e.panels.root_locus_transforms, e);
  $('undo').disabled = studio.history.length === 0;
  $('redo').disabled = studio.future.length === 0;
}

function showMisses(misses) {
  $('misses').replaceChildren(...misses.map((m) => {
    const li = document.createElement('li');
    li.textContent = '✗ missed: ' + m.what + ' — ' + m.advice;
    return li;
  }));
}

function showTable(table) {
  $('table').tBodies[0].replaceChildren(...table.map((row) => {
    const tr = document.createElement('tr');
    for (const cell of row) {
      const td = document.createElement('td');
      td.textContent = cell;
      tr.appendChild(td);
    }
    return tr;
  }));
}

function showParameters(e) {
  $('params').replaceChildren(...e.parameters.map(([name, value]) => {
    const label = document.createElement('label');
    label.textContent = name + ' ';
    const input = document.createElement('input');
    input.type = 'number';
    input.step = 'any';
    input.value = String(value);
    input.id = 'param-' + name;
    input.addEventListener('change', () => {
      const c = Object.assign({}, studio.controller);
      c[name] = Number(input.value);
      evaluate(c, null, true);
    });
    label.appendChild(input);
    return label;
  }));
}

function showPanels(id, svgs, transforms, e) {
  const row = $(id);
  const before = studio.shown[id] || [];
  studio.shown[id] = svgs;
  if (row.children.length !== svgs.length) {
    row.replaceChildren(...svgs.map(() => document.createElement('div')));
  }
  svgs.forEach((svg, i) => {
    const panel = row.children[i];
    panel.className = 'panel';
    panel.dataset.panel = String(i);
    // A panel drawn the same as before (the step response when only the rig changed, …) keeps
    // its SVG; the handles are placed again.
    if (svg !== before[i] || panel.dataset.svg !== '1') {
      panel.innerHTML = svg;
      panel.dataset.svg = '1';
    } else {
      for (const h of panel.querySelectorAll('.handle')) h.remove();
    }
    if (transforms) addHandles(panel, transforms[i], e.roots, i);
  });
}

// The pixel of z in a panel, and z under a pixel: the axis transform the server sent.
function toPixel(t, z) {
  const fx = (z[0] - t.x_range[0]) / (t.x_range[1] - t.x_range[0]);
  const fy = (z[1] - t.y_range[0]) / (t.y_range[1] - t.y_range[0]);
  return [t.x_px[0] + fx * (t.x_px[1] - t.x_px[0]), t.y_px[1] - fy * (t.y_px[1] - t.y_px[0])];
}

function toZ(t, px, py) {
  const fx = (px - t.x_px[0]) / (t.x_px[1] - t.x_px[0]);
  const fy = (t.y_px[1] - py) / (t.y_px[1] - t.y_px[0]);
  return [t.x_range[0] + fx * (t.x_range[1] - t.x_range[0]), t.y_range[0] + fy * (t.y_range[1] - t.y_range[0])];
}

function addHandles(panel, t, roots, panelIndex) {
  for (const root of roots) {
    if (root.index === null) continue;
    const [x, y] = toPixel(t, root.z);
    if (x < t.x_px[0] || x > t.x_px[1] || y < t.y_px[0] || y > t.y_px[1]) continue;
    const handle = document.createElement('div');
    handle.className = 'handle ' + root.kind;
    handle.dataset.kind = root.kind;
    handle.dataset.index = String(root.index);
    handle.dataset.panel = String(panelIndex);
    handle.title = 'drag this ' + root.kind;
    handle.style.left = x + 'px';
    handle.style.top = y + 'px';
    handle.addEventListener('pointerdown', (ev) => startDrag(ev, panelIndex, root));
    panel.appendChild(handle);
  }
}

function startDrag(ev, panelIndex, root) {
  ev.preventDefault();
  const origin = studio.controller;
  let first = true;
  const move = (e) => {
    // Every answer redraws the panels: read the panel now on the page and its transform.
    const panel = document.querySelector('#root-locus .panel[data-panel="' + panelIndex + '"]');
    const t = studio.last.panels.root_locus_transforms[panelIndex];
    const r = panel.getBoundingClientRect();
    const z = toZ(t, e.clientX - r.left, e.clientY - r.top);
    evaluate(origin, { kind: root.kind, index: root.index, z }, first);
    first = false;
  };
  const stop = () => {
    window.removeEventListener('pointermove', move);
    window.removeEventListener('pointerup', stop);
  };
  window.addEventListener('pointermove', move);
  window.addEventListener('pointerup', stop);
}

async function request(path, body) {
  try {
    return await post(path, body);
  } catch (error) {
    setStatus(error.message, true);
    return null;
  }
}

function target() {
  return { zeta: Number($('zeta').value), wn: Number($('wn').value) };
}

function wire() {
  $('load').addEventListener('click', () => {
    const d = studio.designs[Number($('designs').value)];
    if (d) {
      studio.claim = { kind: 'loaded', name: d.name };
      evaluate(d.controller, null, true);
    }
  });
  $('place').addEventListener('click', async () => {
    const { zeta, wn } = target();
    const c = await request('/api/form', { kind: $('form').value, damping_ratio: zeta, natural_frequency_rad_s: wn });
    if (c) {
      studio.claim = { kind: 'pole_placement', damping_ratio: zeta, natural_frequency_rad_s: wn };
      evaluate(c, null, true);
    }
  });
  $('gain-zeta').addEventListener('click', async () => {
    const c = await request('/api/gain', { controller: studio.controller, damping_ratio: target().zeta });
    if (c) evaluate(c, null, true);
  });
  $('gain-wn').addEventListener('click', async () => {
    const c = await request('/api/gain', { controller: studio.controller, natural_frequency_rad_s: target().wn });
    if (c) evaluate(c, null, true);
  });
  const gain = $('gain');
  gain.addEventListener('input', () => {
    if (studio.gainBase === null) studio.gainBase = studio.controller;
    const c = Object.assign({}, studio.gainBase);
    c.K = studio.gainBase.K * Math.pow(10, Number(gain.value));
    evaluate(c, null, studio.gainBase === studio.controller);
  });
  gain.addEventListener('change', () => {
    studio.gainBase = null;
    gain.value = '0';
  });
  // The rig, undo/redo and save act on the part shown.
  const again = () => (studio.mode === 'ss' ? evaluateSs(ss.spec, false) : evaluate(studio.controller, null, false));
  for (const id of ['rig-on', 'vary', 'seed']) $(id).addEventListener('change', again);
  $('undo').addEventListener('click', () => {
    if (studio.mode === 'ss') {
      if (!ss.history.length) return;
      ss.future.push(ss.spec);
      evaluateSs(ss.history.pop(), false);
      return;
    }
    if (!studio.history.length) return;
    studio.future.push(studio.controller);
    evaluate(studio.history.pop(), null, false);
  });
  $('redo').addEventListener('click', () => {
    if (studio.mode === 'ss') {
      if (!ss.future.length) return;
      ss.history.push(ss.spec);
      evaluateSs(ss.future.pop(), false);
      return;
    }
    if (!studio.future.length) return;
    studio.history.push(studio.controller);
    evaluate(studio.future.pop(), null, false);
  });
  $('save').addEventListener('click', async () => {
    if (studio.mode === 'ss') return saveSs();
    const saved = await request('/api/save', {
      controller: studio.controller,
      initials: $('initials').value,
      folder: $('folder').value,
      replace: $('replace').checked,
      origin: studio.claim,
    });
    if (saved) {
      setStatus('saved ' + saved.m_file + ' and ' + saved.design_file, false);
      document.body.dataset.saved = saved.m_file;
    }
  });
}

async function main() {
  wire();
  wireSs();
  const start = await (await fetch('/api/start')).json();
  $('plant').textContent = 'G(z) = ' + start.plant + ' — ' + start.plant_source + ', T = ' + start.sample_time_s + ' s';
  studio.designs = start.designs;
  $('designs').replaceChildren(...start.designs.map((d, i) => {
    const option = document.createElement('option');
    option.value = String(i);
    option.textContent = d.name;
    return option;
  }));
  $('form').replaceChildren(...start.forms.map(([name, formula]) => {
    const option = document.createElement('option');
    option.value = name;
    option.textContent = name + ': D(z) = ' + formula;
    return option;
  }));
  startSs(start);
  showMode('tf');
  $('zeta').value = String(start.target[0]);
  $('wn').value = String(Number(start.target[1].toPrecision(4)));
  if (start.designs.length) {
    studio.claim = { kind: 'loaded', name: start.designs[0].name };
    await evaluate(start.designs[0].controller, null, false);
  }
  // The page's address may ask for Part II: http://127.0.0.1:PORT/#state-space.
  if (location.hash === '#state-space' && !$('part').querySelector('option[value="ss"]').disabled) {
    showMode('ss');
    if (ss.designs.length) await loadSs(0);
  }
  document.body.dataset.ready = '1';
}

main();
