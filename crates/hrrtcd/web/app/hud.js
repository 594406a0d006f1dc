// The heads-up display: the daemon's status counters, the planner's mode,
// the device link, this page's own link and whether it drives the part.
// Each value has its own element (`hud-<name>`), for people and for tests.

const FIELDS = ['link-page', 'state', 'mode', 'link', 'nodes', 'edges', 'drawn', 'iterations', 'rate', 'elapsed', 'random', 'operator', 'contact', 'driving', 'scene'];

export class Hud {
  constructor(root) {
    this.cells = {};
    for (const name of FIELDS) {
      const row = document.createElement('div');
      const label = document.createElement('span');
      label.className = 'label';
      label.textContent = name.replace('-', ' ');
      const value = document.createElement('span');
      value.id = `hud-${name}`;
      value.className = 'value';
      value.textContent = '–';
      row.append(label, value);
      root.append(row);
      this.cells[name] = value;
    }
  }

  set(name, value) {
    const cell = this.cells[name];
    if (cell && cell.textContent !== String(value)) cell.textContent = String(value);
  }

  status(s) {
    this.set('state', s.state);
    this.set('link', s.link);
    this.set('nodes', s.nodes);
    this.set('edges', s.edges);
    this.set('iterations', s.iterations);
    this.set('rate', `${Math.round(s.iterations_per_s)}/s`);
    this.set('elapsed', `${s.elapsed_s.toFixed(1)} s`);
    for (const k of ['random', 'operator', 'contact']) this.set(k, `${s.sources[k].accepted} / ${s.sources[k].drawn}`);
    this.set('scene', s.scene || 'none');
  }
}
