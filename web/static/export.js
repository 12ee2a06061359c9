// Export that fits a pipeline: the chosen behaviour, trimmed with the in and out
// handles of the player's timeline, or every selected result at once, as files named
// from clip and span (the server's Content-Disposition), each confirmed on the page.
const $ = (id) => document.getElementById(id);

// The file name the server gave (attachment; filename="14_06_490-1070.bvh").
const fileName = (res, fallback) => {
  const m = /filename="([^"]+)"/.exec(res.headers.get('Content-Disposition') || '');
  return m ? m[1] : fallback;
};

async function download(url, fallback) {
  const res = await fetch(url);
  if (!res.ok) {
    let message = res.statusText;
    try { message = (await res.json()).error || message; } catch { /* not JSON */ }
    throw new Error(`export failed: ${message}`);
  }
  const name = fileName(res, fallback);
  const blob = await res.blob();
  const link = document.createElement('a');
  link.href = URL.createObjectURL(blob);
  link.download = name;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 10000);
  return { name, bytes: blob.size };
}

// `chosen()`: {hit, frames} of the behaviour in the player (frames at the index rate);
// `selected()`: ids ticked for batch export; `feedback`: {confirm, showError}.
export function setupExport({ chosen, selected, feedback, onExported }) {
  const trim = { in: 0, out: 0 };  // index frames of the chosen behaviour, out exclusive
  const sourceFrame = (hit, f, frames) =>
    hit.start_frame + Math.round((f / frames) * (hit.end_frame - hit.start_frame));
  const showTrim = () => {
    const c = chosen();
    if (!c) return;
    const n = c.frames;
    $('trim-in').value = trim.in; $('trim-out').value = trim.out;
    $('trim-in').max = $('trim-out').max = String(n);
    const secs = (f) => (f / c.fps).toFixed(2);
    $('trim-label').textContent = trim.in === 0 && trim.out === n ? 'whole behaviour'
      : `trimmed ${secs(trim.in)}–${secs(trim.out)} s of ${secs(n)} s`;
    const bar = $('trim-range');
    bar.style.left = `${(trim.in / n) * 100}%`;
    bar.style.width = `${((trim.out - trim.in) / n) * 100}%`;
  };
  const api = {
    // A new behaviour in the player: the trim spans all of it.
    reset() { const c = chosen(); if (!c) return; trim.in = 0; trim.out = c.frames; showTrim(); },
    setIn(f) { const c = chosen(); if (!c) return; trim.in = Math.max(0, Math.min(f, trim.out - 2)); showTrim(); },
    setOut(f) { const c = chosen(); if (!c) return; trim.out = Math.min(c.frames, Math.max(f, trim.in + 2)); showTrim(); },
    trim: () => ({ ...trim }),
    // The chosen behaviour's URL with its trim in source frames and the chosen format.
    url() {
      const c = chosen(); if (!c) return null;
      const params = new URLSearchParams(formatParam());
      if (trim.in !== 0 || trim.out !== c.frames) {
        params.set('from', sourceFrame(c.hit, trim.in, c.frames));
        params.set('to', sourceFrame(c.hit, trim.out, c.frames));
      }
      const query = params.toString();
      return `/api/behaviors/${c.hit.id}/bvh${query ? `?${query}` : ''}`;
    },
    format: () => $('export-format').value,
  };
  // BVH needs no parameter (the server's default); fbx and glb do.
  function formatParam() {
    const format = $('export-format').value;
    return format === 'bvh' ? {} : { format };
  }
  $('trim-in').addEventListener('input', () => api.setIn(Number($('trim-in').value)));
  $('trim-out').addEventListener('input', () => api.setOut(Number($('trim-out').value)));
  $('export').addEventListener('click', async () => {
    const url = api.url();
    if (!url) return;
    try {
      const file = await download(url, `behavior.${api.format()}`);
      feedback.confirm(`Saved ${file.name} (${(file.bytes / 1024).toFixed(0)} KB) to your downloads`);
      onExported?.([file.name]);
    } catch (e) { feedback.showError(e.message); }
  });
  $('export-selected').addEventListener('click', async () => {
    const ids = selected();
    if (!ids.length) { feedback.showError('Tick "select" on the results to export first.'); return; }
    const names = [];
    try {
      const query = new URLSearchParams(formatParam()).toString();
      for (const id of ids) {
        const url = `/api/behaviors/${id}/bvh${query ? `?${query}` : ''}`;
        names.push((await download(url, `behavior-${id}.${api.format()}`)).name);
      }
      feedback.confirm(`Saved ${names.length} files: ${names.join(', ')}`);
      onExported?.(names);
    } catch (e) { feedback.showError(`${e.message} (after ${names.length} of ${ids.length} files)`); }
  });
  return api;
}
