// servolab studio, Part II: a state-space design as the page edits it (the gain by pole
// placement or LQR with Bryson's maxima, the estimator and its gain, integral action, the
// reference input). It does no control math: it sends the design's specification and shows
// what the server designed, ran and drew. Loaded before studio.js, whose helpers it uses once
// studio.js's main() has started.
'use strict';

const ss = {
  spec: null,
  history: [],
  future: [],
  designs: [],
  stateNames: [],
  kalmanNoise: null,
  // The last gain of each kind shown, so switching back and forth keeps the values.
  gains: {},
  estimatorPoles: null,
};

function showMode(mode) {
  studio.mode = mode;
  $('part').value = mode;
  $('ss-controls').hidden = mode !== 'ss';
  $('controls').hidden = mode !== 'tf';
  for (const e of document.querySelectorAll('.tf-only')) e.hidden = mode !== 'tf';
  for (const e of document.querySelectorAll('.ss-only')) e.hidden = mode !== 'ss';
  $('save-what').textContent = mode === 'ss'
    ? "the state-space lab file <initials>ss….m (servolab statespace's format)"
    : 'the .m (the lab\'s format) and the design JSON';
  for (const id of ['gm', 'pm', 'ms']) setFigure(id, null, 4);
  $('undo').disabled = currentHistory().length === 0;
  $('redo').disabled = currentFuture().length === 0;
}

function currentHistory() { return studio.mode === 'ss' ? ss.history : studio.history; }
function currentFuture() { return studio.mode === 'ss' ? ss.future : studio.future; }

// Evaluates `spec` (studio.js's evaluateAt). `record`: whether the shown design goes on the
// undo stack first.
function evaluateSs(spec, record) {
  return evaluateAt('/api/ss/evaluate', { spec }, () => {
    if (record && ss.spec) {
      ss.history.push(ss.spec);
      ss.future = [];
    }
  }, showSs);
}

function vectorText(values) {
  return '[' + values.map((v) => number(v, 6)).join(', ') + ']';
}

function polesText(poles) {
  return poles.map((p) => number(p.re, 5) + (p.im === 0 ? '' : (p.im < 0 ? ' − ' : ' + ') + number(Math.abs(p.im), 5) + 'j')).join(', ');
}

function showSs(e) {
  ss.spec = e.spec;
  ss.last = e;
  ss.gains[e.spec.gain.kind] = e.spec.gain;
  if (e.spec.estimator_source.source === 'poles' && e.spec.estimator_source.poles.length) {
    ss.estimatorPoles = e.spec.estimator_source.poles;
  }
  setFigure('rms-model', e.headline.rms_model_counts, 4);
  setFigure('rms-rig', e.headline.rms_rig_counts, 4);
  setFigure('gm', e.headline.gain_margin_db, 4);
  setFigure('pm', e.headline.phase_margin_deg, 4);
  setFigure('ms', e.headline.sensitivity_peak, 4);
  $('stable').textContent = e.headline.closed_loop_stable ? 'closed loop stable' : 'closed loop UNSTABLE';
  $('stable').className = e.headline.closed_loop_stable ? '' : 'unstable';
  let text = e.name + ' — ' + e.structure + '. K = ' + vectorText(e.gain);
  if (e.integral_gain !== null) text += ', Ki = ' + number(e.integral_gain, 6);
  text += ', N̄ = ' + number(e.nbar, 6);
  if (e.estimator_gain) text += ', L (' + e.estimator_gain[0] + ' form) = ' + vectorText(e.estimator_gain[1]);
  text += '. Closed-loop poles ' + polesText(e.closed_loop_poles);
  if (e.estimator_poles.length) text += '; estimator poles ' + polesText(e.estimator_poles);
  text += '. Saves as ' + e.file_name + '.';
  $('tf').textContent = text;
  $('rig-words').textContent = 'Rig: ' + e.rig + '.';
  showMisses(e.misses);
  showTable(e.table);
  showSsControls(e.spec);
  showPanels('ss-poles', e.panels.poles, null, e);
  showPanels('ss-bode', e.panels.bode, null, e);
  showPanels('step', e.panels.step, null, e);
  showPanels('run', e.panels.run, null, e);
  $('undo').disabled = ss.history.length === 0;
  $('redo').disabled = ss.future.length === 0;
}

// One pole of a list as inputs: a ζ/ωn pair, or an s- or z-plane point.
function poleRow(pole, onChange, id) {
  const row = document.createElement('span');
  row.className = 'pole-row';
  const kind = document.createElement('select');
  for (const [value, label] of [['damping_frequency', 'ζ, ωn'], ['s_plane', 's ='], ['z_plane', 'z =']]) {
    const option = document.createElement('option');
    option.value = value;
    option.textContent = label;
    kind.appendChild(option);
  }
  kind.value = pole.kind;
  const pair = pole.kind === 'damping_frequency';
  const values = pair ? [pole.zeta, pole.wn_rad_s] : [pole.re, pole.im];
  const inputs = values.map((v, i) => {
    const input = document.createElement('input');
    input.type = 'number';
    input.step = 'any';
    input.value = String(v);
    input.id = id + '-' + i;
    input.title = pair ? ['ζ', 'ωn (rad/s)'][i] : ['real part', 'imaginary part (its conjugate is added)'][i];
    return input;
  });
  const read = () => {
    const [a, b] = inputs.map((i) => Number(i.value));
    if (kind.value === 'damping_frequency') {
      return pair ? { kind: kind.value, zeta: a, wn_rad_s: b } : { kind: kind.value, zeta: 0.7, wn_rad_s: 10 };
    }
    return pair ? { kind: kind.value, re: kind.value === 'z_plane' ? 0.5 : -10, im: 0 } : { kind: kind.value, re: a, im: b };
  };
  for (const element of [kind, ...inputs]) element.addEventListener('change', () => onChange(read()));
  row.append(kind, ...inputs);
  return row;
}

function poleList(container, poles, idPrefix, onChange) {
  container.replaceChildren(...poles.map((pole, i) => poleRow(pole, (changed) => {
    const next = poles.slice();
    next[i] = changed;
    onChange(next);
  }, idPrefix + '-' + i)));
}

function numberInput(id, value, label, onChange) {
  const wrap = document.createElement('label');
  wrap.textContent = label + ' ';
  const input = document.createElement('input');
  input.type = 'number';
  input.step = 'any';
  input.id = id;
  input.value = String(value);
  input.addEventListener('change', () => onChange(Number(input.value)));
  wrap.appendChild(input);
  return wrap;
}

function withSpec(change) {
  const spec = JSON.parse(JSON.stringify(ss.spec));
  change(spec);
  evaluateSs(spec, true);
}

function showGainParams(spec) {
  const box = $('ss-gain-params');
  const gain = spec.gain;
  if (gain.kind === 'pole_placement') {
    poleList(box, gain.poles, 'ss-pole', (poles) => withSpec((s) => { s.gain.poles = poles; }));
    return;
  }
  const names = ss.stateNames.concat(spec.integral ? ['integral of y − r (counts·samples)'] : []);
  box.replaceChildren(...gain.state_max.map((v, i) => numberInput('ss-max-' + i, v, 'max ' + (names[i] || 'state ' + (i + 1)), (value) => withSpec((s) => { s.gain.state_max[i] = value; }))),
    numberInput('ss-max-u', gain.command_max_v, 'max |u| (V)', (value) => withSpec((s) => { s.gain.command_max_v = value; })));
}

function showSourceParams(spec) {
  const box = $('ss-source-params');
  const source = spec.estimator_source;
  if (spec.estimator === 'none') {
    box.replaceChildren();
    return;
  }
  if (source.source === 'poles') {
    poleList(box, source.poles, 'ss-est', (poles) => withSpec((s) => { s.estimator_source.poles = poles; }));
    return;
  }
  box.replaceChildren(
    numberInput('ss-process', source.noise.process_variance_v2, 'input noise variance (V²)', (v) => withSpec((s) => { s.estimator_source.noise.process_variance_v2 = v; })),
    numberInput('ss-measurement', source.noise.measurement_variance_counts2, 'measurement variance (counts²)', (v) => withSpec((s) => { s.estimator_source.noise.measurement_variance_counts2 = v; })));
}

function showSsControls(spec) {
  $('ss-gain').value = spec.gain.kind;
  $('ss-estimator').value = spec.estimator;
  $('ss-source').value = spec.estimator_source.source;
  $('ss-source').disabled = spec.estimator === 'none';
  $('ss-integral').checked = spec.integral !== null;
  $('ss-antiwindup').value = spec.integral || 'conditional_integration';
  $('ss-antiwindup').disabled = spec.integral === null;
  $('ss-feedforward').value = spec.feedforward;
  $('ss-friction').value = spec.friction_feedforward_v === null ? '' : String(spec.friction_feedforward_v);
  showGainParams(spec);
  showSourceParams(spec);
}

// The ωn of the first ζ/ωn pair of the controller's poles (10 rad/s without one): where the
// page puts a pole it adds, a starting value for the server to design with.
function dominantWn(spec) {
  const poles = spec.gain.kind === 'pole_placement' ? spec.gain.poles : [];
  const pair = poles.find((p) => p.kind === 'damping_frequency');
  return pair ? pair.wn_rad_s : 10;
}

function wireSs() {
  $('part').addEventListener('change', async () => {
    showMode($('part').value);
    if (studio.mode === 'ss' && !ss.spec && ss.designs.length) await loadSs(0);
    else if (studio.mode === 'ss' && ss.spec) evaluateSs(ss.spec, false);
    else if (studio.mode === 'tf' && studio.controller) evaluate(studio.controller, null, false);
  });
  $('ss-load').addEventListener('click', () => loadSs(Number($('ss-designs').value)));
  $('ss-gain').addEventListener('change', () => withSpec((s) => {
    const kind = $('ss-gain').value;
    s.gain = ss.gains[kind] || (kind === 'lqr'
      ? { kind, state_max: ss.stateNames.map(() => 100), command_max_v: 4 }
      : { kind, poles: [{ kind: 'damping_frequency', zeta: 0.7, wn_rad_s: 10 }] });
  }));
  $('ss-estimator').addEventListener('change', () => withSpec((s) => {
    s.estimator = $('ss-estimator').value;
    if (s.estimator_source.source === 'poles' && !s.estimator_source.poles.length) {
      s.estimator_source.poles = ss.estimatorPoles || [{ kind: 'damping_frequency', zeta: 0.7, wn_rad_s: 4 * dominantWn(s) }];
    }
  }));
  $('ss-source').addEventListener('change', () => withSpec((s) => {
    s.estimator_source = $('ss-source').value === 'kalman'
      ? { source: 'kalman', noise: ss.kalmanNoise }
      : { source: 'poles', poles: ss.estimatorPoles || [{ kind: 'damping_frequency', zeta: 0.7, wn_rad_s: 4 * dominantWn(s) }] };
  }));
  $('ss-integral').addEventListener('change', () => withSpec((s) => {
    const on = $('ss-integral').checked;
    s.integral = on ? $('ss-antiwindup').value : null;
    // The integrator is one more state: one more pole (at s = −ωn) or Bryson maximum.
    if (s.gain.kind === 'pole_placement') {
      if (on) s.gain.poles.push({ kind: 's_plane', re: -dominantWn(s), im: 0 });
      else s.gain.poles.pop();
    } else if (on) s.gain.state_max.push(s.gain.state_max[0]);
    else s.gain.state_max.pop();
  }));
  $('ss-antiwindup').addEventListener('change', () => withSpec((s) => { s.integral = $('ss-antiwindup').value; }));
  $('ss-feedforward').addEventListener('change', () => withSpec((s) => { s.feedforward = $('ss-feedforward').value; }));
  $('ss-friction').addEventListener('change', () => withSpec((s) => {
    const text = $('ss-friction').value.trim();
    s.friction_feedforward_v = text === '' ? null : Number(text);
  }));
}

async function loadSs(index) {
  const d = ss.designs[index];
  if (!d) return;
  $('ss-designs').value = String(index);
  $('ss-note').textContent = d.note;
  await evaluateSs(d.spec, true);
}

function startSs(start) {
  const s = start.state_space;
  ss.designs = s.designs;
  ss.stateNames = s.state_names;
  ss.kalmanNoise = s.kalman_noise;
  for (const d of s.designs) if (!ss.gains[d.spec.gain.kind]) ss.gains[d.spec.gain.kind] = d.spec.gain;
  const option = $('part').querySelector('option[value="ss"]');
  if (s.unavailable) {
    option.disabled = true;
    option.textContent += ' (' + s.unavailable + ')';
  } else {
    $('ss-plant').textContent = 'Design model: ' + s.plant_words + '.';
  }
  $('ss-designs').replaceChildren(...s.designs.map((d, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = d.name;
    return o;
  }));
}

async function saveSs() {
  const saved = await request('/api/ss/save', {
    spec: ss.spec,
    initials: $('initials').value,
    folder: $('folder').value,
    replace: $('replace').checked,
  });
  if (saved) {
    setStatus('saved ' + saved.m_file, false);
    document.body.dataset.saved = saved.m_file;
  }
}
