// Looping skeleton previews on 2D canvases (one per result; a WebGL context each
// would be too many), front view, body-centred joints (+X the figure's left, +Y up).
export function drawSkeleton(ctx, joints, bones, color = '#e0a030') {
  const { width: w, height: h } = ctx.canvas;
  ctx.clearRect(0, 0, w, h);
  const scale = h / 2.3;
  const px = (j) => [w / 2 + joints[3 * j] * scale, h * 0.45 - joints[3 * j + 1] * scale];
  ctx.strokeStyle = '#3a3f4a'; ctx.beginPath(); ctx.moveTo(0, h * 0.45 + 0.95 * scale); ctx.lineTo(w, h * 0.45 + 0.95 * scale); ctx.stroke();
  ctx.strokeStyle = color; ctx.lineWidth = 3; ctx.lineCap = 'round';
  ctx.beginPath();
  for (const [a, b] of bones) { const p = px(a), q = px(b); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); }
  ctx.stroke();
  const [hx, hy] = px(13); ctx.beginPath(); ctx.arc(hx, hy, 0.1 * scale, 0, 2 * Math.PI); ctx.stroke();
}

// Plays `motion` ({fps, bones, frames}) in a loop on `canvas` until stop() is called.
export function loopPreview(canvas, motion) {
  const ctx = canvas.getContext('2d');
  canvas.width = canvas.clientWidth || 180; canvas.height = canvas.clientHeight || 150;
  const start = performance.now();
  let handle = 0, shown = -1;
  const tick = (now) => {
    const n = motion.frames.length;
    // rAF times can precede `start` by a frame; draw each motion frame once.
    const f = n ? Math.max(0, Math.floor(((now - start) / 1000) * motion.fps)) % n : -1;
    if (f >= 0 && f !== shown) { drawSkeleton(ctx, motion.frames[f], motion.bones); shown = f; }
    handle = requestAnimationFrame(tick);
  };
  handle = requestAnimationFrame(tick);
  return { stop: () => cancelAnimationFrame(handle) };
}
