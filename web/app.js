// The web view's router: hash routes, one view mounted at a time; a view is
// a function (root, ...params) returning its cleanup (timers, event streams).

import { controllerView, controllersView } from './controllers.js';
import { experimentView, experimentsView } from './experiments.js';

const routes = [
  [/^#?\/?$/, controllersView],
  [/^#\/controllers\/?$/, controllersView],
  [/^#\/controllers\/([^/]+)$/, controllerView],
  [/^#\/experiments\/?$/, experimentsView],
  [/^#\/experiments\/([^/]+)$/, experimentView],
];

let cleanup = null;

function route() {
  if (cleanup) cleanup();
  cleanup = null;
  const root = document.getElementById('view');
  root.replaceChildren();
  const hash = location.hash;
  for (const [pattern, view] of routes) {
    const match = hash.match(pattern);
    if (match) {
      const section = match[0].startsWith('#/experiments') ? 'experiments' : 'controllers';
      for (const link of document.querySelectorAll('nav a[data-section]')) {
        if (link.dataset.section === section) link.setAttribute('aria-current', 'page');
        else link.removeAttribute('aria-current');
      }
      cleanup = view(root, ...match.slice(1).map(decodeURIComponent));
      document.title = `drcd · ${section}`;
      return;
    }
  }
  const heading = document.createElement('h1');
  heading.textContent = `No such page: ${hash}`;
  root.append(heading);
}

window.addEventListener('hashchange', route);
route();
