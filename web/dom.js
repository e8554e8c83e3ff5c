// Small DOM and formatting helpers shared by the views.

/** el('a', {href: '#/x', class: 'c'}, 'text', child...): an element. */
export function el(tag, attributes = {}, ...children) {
  const element = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') element.className = value;
    else if (key === 'text') element.textContent = value;
    else if (key.startsWith('on')) element.addEventListener(key.slice(2), value);
    else element.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    element.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return element;
}

/** A number in at most 4 significant digits ("–" for none). */
export function fmt(value, digits = 4) {
  if (value === null || value === undefined || !Number.isFinite(value)) return '–';
  if (value !== 0 && (Math.abs(value) >= 1e6 || Math.abs(value) < 1e-3)) return value.toExponential(digits - 1);
  return String(Number(value.toPrecision(digits)));
}

/** A vector as "[a, b, ...]". */
export function fmtVector(vector) {
  return Array.isArray(vector) ? `[${vector.map((v) => fmt(v)).join(', ')}]` : '–';
}

/** A table with a caption, header cells and rows of cells (strings or nodes). */
export function table(caption, headers, rows, attributes = {}) {
  return el('table', attributes,
    el('caption', {}, caption),
    el('thead', {}, el('tr', {}, headers.map((h) => el('th', { scope: 'col' }, h)))),
    el('tbody', {}, rows.map((cells) => el('tr', {}, cells.map((c) => el('td', {}, c))))));
}

/** Shows an error (or clears it with null) in the view's alert line. */
export function showError(element, error) {
  element.textContent = error ? String(error.message || error) : '';
  element.hidden = !error;
}

/** setInterval that stops when the returned function is called. */
export function every(ms, task) {
  let stopped = false;
  let timer = null;
  const run = async () => {
    if (stopped) return;
    try {
      await task();
    } catch {
      // the task shows its own errors; the next run tries again
    } finally {
      if (!stopped) timer = setTimeout(run, typeof ms === 'function' ? ms() : ms);
    }
  };
  run();
  return () => {
    stopped = true;
    clearTimeout(timer);
  };
}
