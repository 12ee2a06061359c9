// Plain feedback: errors shown as errors (a banner that says what went wrong and stays
// until the next success or a click), short confirmations, and the figures meant for
// developers kept in a closed debug panel.
const $ = (id) => document.getElementById(id);

let toastTimer = 0;

// An error for people: a red banner at the top, announced to screen readers.
export function showError(message) {
  const banner = $('error');
  banner.querySelector('.text').textContent = message;
  banner.hidden = false;
}

export function clearError() { $('error').hidden = true; }

// A confirmation that fades after a few seconds ("Saved 14_06_490-1070.bvh").
export function confirm(message) {
  const toast = $('toast');
  toast.textContent = message;
  toast.title = message;  // one line in the header: the whole text on hover
  toast.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { toast.hidden = true; }, 6000);
}

// One line of the debug panel, by key (latency figures, query times, clock sync).
export function debug(key, text) {
  let line = document.querySelector(`#debug-lines [data-key="${key}"]`);
  if (!line) {
    line = document.createElement('div');
    line.dataset.key = key;
    $('debug-lines').append(line);
  }
  line.textContent = text;
}

export function setupFeedback() {
  $('error').querySelector('button').addEventListener('click', clearError);
}
