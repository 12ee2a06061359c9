// The virtual puppet's controls: values named in words and grouped by limb (the torso
// first), presets, mirroring a limb onto the other side, undo and redo, and the
// keyboard shortcuts (Ctrl+Z, Ctrl+Shift+Z / Ctrl+Y, Space to record). Slider ids stay
// `dof-<name>` (tests and docs name them); the words are labels.
import { ANGLES, TORSO, PRESETS, applyPreset, mirrorLimb } from './puppet.js';
import { History } from './history.js';

// [group id, title, [[dof name, words]...], the side a mirror copies onto]
const GROUPS = [
  ['torso', 'Torso', [['torso_yaw', 'turn', '+ to its left'], ['torso_pitch', 'lean forward / back', '+ forward'],
    ['torso_roll', 'lean sideways', '+ to its right']]],
  ['left_arm', 'Left arm', [['l_shoulder_abd', 'raise sideways'], ['l_shoulder_flex', 'raise forward'],
    ['l_shoulder_twist', 'twist'], ['l_elbow_flex', 'bend elbow']], 'right arm'],
  ['right_arm', 'Right arm', [['r_shoulder_abd', 'raise sideways'], ['r_shoulder_flex', 'raise forward'],
    ['r_shoulder_twist', 'twist'], ['r_elbow_flex', 'bend elbow']], 'left arm'],
  ['left_leg', 'Left leg', [['l_hip_flex', 'raise forward'], ['l_hip_abd', 'out to the side'], ['l_knee_flex', 'bend knee']], 'right leg'],
  ['right_leg', 'Right leg', [['r_hip_flex', 'raise forward'], ['r_hip_abd', 'out to the side'], ['r_knee_flex', 'bend knee']], 'left leg'],
];

const el = (tag, props = {}, ...children) => {
  const e = Object.assign(document.createElement(tag), props);
  e.append(...children);
  return e;
};

// Where a DOF's value lives: [array getter, index, lo, hi].
function dofOf(puppet, name) {
  const a = ANGLES.findIndex(([n]) => n === name);
  if (a >= 0) return [() => puppet.angles, a, ANGLES[a][1], ANGLES[a][2]];
  const t = TORSO.findIndex(([n]) => n === name);
  return [() => puppet.torso, t, TORSO[t][1], TORSO[t][2]];
}

// A field where typing is text editing, so shortcuts leave it alone.
const isTextField = (t) => t instanceof HTMLTextAreaElement || t?.isContentEditable ||
  (t instanceof HTMLInputElement && !['range', 'checkbox', 'radio', 'button', 'file', 'color'].includes(t.type));
// Controls that Space itself operates (Enter does not), so Space stays theirs.
const spaceOperates = (t) => t instanceof HTMLSelectElement ||
  (t instanceof HTMLInputElement && ['checkbox', 'radio', 'file'].includes(t.type));

// Builds the panel into `container`. onPose() runs after every change of the pose
// (to stream it); snapshot/restore extend the undo state (the timeline's keys).
// record() toggles recording. Returns {refresh, history, commit, applyPose}.
export function mountPuppetPanel({ container, resetButton, puppet, onPose, record, extra }) {
  const rows = [];
  const changed = () => { refresh(); onPose(); };

  const bar = el('div', { className: 'row puppet-bar' });
  const presets = el('div', { className: 'row presets', role: 'group' }, el('span', { textContent: 'pose:' }));
  for (const [name, p] of Object.entries(PRESETS)) {
    const b = el('button', { type: 'button', id: `preset-${name}`, textContent: p.label });
    b.addEventListener('click', () => { applyPreset(puppet, name); changed(); history.commit(); });
    presets.append(b);
  }
  const undo = el('button', { type: 'button', id: 'undo', textContent: '↶ undo', title: 'Ctrl+Z' });
  const redo = el('button', { type: 'button', id: 'redo', textContent: '↷ redo', title: 'Ctrl+Shift+Z or Ctrl+Y' });
  bar.append(undo, redo, el('span', { className: 'hint', textContent: 'Space: record · arrows change a focused value' }));
  container.append(presets, bar);

  const groups = el('div', { className: 'dof-groups' });
  for (const [id, title, dofs, other] of GROUPS) {
    const legend = el('legend', { textContent: title });
    const set = el('fieldset', { className: 'dof-group', id: `group-${id}` }, legend);
    if (other) {
      const m = el('button', { type: 'button', className: 'mirror', id: `mirror-${id}`, textContent: `mirror → ${other}`,
        title: `copy the ${title.toLowerCase()}'s angles onto the ${other}` });
      m.addEventListener('click', () => { mirrorLimb(puppet, id); changed(); history.commit(); });
      legend.append(' ', m);
    }
    for (const [name, words, sign] of dofs) {
      const [arr, i, lo, hi] = dofOf(puppet, name);
      const label = el('label', { htmlFor: 'dof-' + name, textContent: words, title: sign ? `degrees, ${sign}` : 'degrees' });
      const range = el('input', { type: 'range', min: lo, max: hi, step: 1, id: 'dof-' + name });
      const number = el('input', { type: 'number', min: lo, max: hi, step: 1, id: 'val-' + name, className: 'dof-value' });
      number.setAttribute('aria-label', `${title} ${words} (degrees)`);
      const set1 = (v) => {
        if (!Number.isFinite(v)) return;
        arr()[i] = Math.min(hi, Math.max(lo, v)); changed();
      };
      range.addEventListener('input', () => set1(Number(range.value)));
      number.addEventListener('input', () => { if (number.value !== '') set1(Number(number.value)); });
      // One undo step per finished move: a slider's release, an arrow key, a typed value.
      range.addEventListener('change', () => history.commit());
      number.addEventListener('change', () => { history.commit(); refresh(); });
      set.append(label, range, number);
      rows.push(() => {
        const v = Math.round(arr()[i]);
        range.value = v;
        if (document.activeElement !== number) number.value = v;
      });
    }
    groups.append(set);
  }
  container.append(groups);

  function refresh() { rows.forEach((f) => f()); }
  const history = new History(
    () => ({ angles: puppet.angles.slice(), torso: puppet.torso.slice(), ...extra.snapshot() }),
    (s) => { puppet.angles = s.angles; puppet.torso = s.torso; extra.restore(s); changed(); });
  const buttons = () => { undo.disabled = !history.undos.length; redo.disabled = !history.redos.length; };
  history.onChange = buttons;
  buttons();
  undo.addEventListener('click', () => history.undo());
  redo.addEventListener('click', () => history.redo());
  resetButton?.addEventListener('click', (e) => {
    e.preventDefault();  // inside <summary>: do not fold the panel
    puppet.reset(); changed(); history.commit();
  });

  document.addEventListener('keydown', (e) => {
    if (isTextField(e.target) && !(e.target.type === 'number' && e.target.classList.contains('dof-value'))) return;
    const ctrl = e.ctrlKey || e.metaKey;
    const key = e.key.toLowerCase();
    if (ctrl && key === 'z') { e.preventDefault(); if (e.shiftKey) history.redo(); else history.undo(); return; }
    if (ctrl && key === 'y') { e.preventDefault(); history.redo(); return; }
    if (e.key === ' ' && !ctrl && !e.altKey && !isTextField(e.target) && !spaceOperates(e.target)) {
      // Space records even with a button focused (Enter still presses buttons).
      e.preventDefault();
      if (!e.repeat) record();
    }
  });
  // A focused button would also take Space's key-up as a press.
  document.addEventListener('keyup', (e) => {
    if (e.key === ' ' && !isTextField(e.target) && !spaceOperates(e.target)) e.preventDefault();
  });

  refresh();
  return { refresh, history, commit: () => history.commit(), applyPose: changed };
}
