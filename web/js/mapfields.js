// The map's bounds and time budget fields (the "Map bounds and time budget" section), and the
// service's errors about them.

import { EMPTY_DOC } from './request.js';

const BOUND_IDS = ['bmin-x', 'bmin-y', 'bmax-x', 'bmax-y'];

/** section: the <details>; $: id -> element. */
export function installMapFields(store, section, $) {
  const fields = () => section.querySelectorAll('.field');

  function show(doc) {
    const b = doc.world.bounds;
    $('bounds-on').checked = !!b;
    const v = b || EMPTY_DOC.world.bounds;
    [v.min[0], v.min[1], v.max[0], v.max[1]].forEach((x, k) => {
      $(BOUND_IDS[k]).value = String(x);
      $(BOUND_IDS[k]).disabled = !b;
    });
    $('max-time').value = doc.max_time ?? '';
  }

  function showError(err) {
    $('map-error').textContent = err ? err.message : '';
    fields().forEach((f) => f.classList.toggle('invalid', !!err && err.field.startsWith(f.dataset.field)));
    if (err) section.open = true;
  }

  function read() {
    const n = (id) => Number($(id).value);
    const t = $('max-time').value.trim();
    store.commit((doc) => {
      doc.world.bounds = $('bounds-on').checked ? { min: [n('bmin-x'), n('bmin-y')], max: [n('bmax-x'), n('bmax-y')] } : null;
      if (t === '') delete doc.max_time;
      else doc.max_time = Number(t);
    });
  }

  for (const id of ['bounds-on', ...BOUND_IDS, 'max-time']) $(id).addEventListener('change', read);
  store.subscribe((st, prev) => {
    if (st.doc !== prev.doc) show(st.doc);
    if (st.mapError !== prev.mapError) showError(st.mapError);
  });
  show(store.get().doc);
}
