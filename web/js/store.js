// The page's state in one place. Modules read it with get() and change it only through set(),
// edit(), commit(), undo(), redo() and replace(); every change is announced to the subscribers,
// so no module has to remember to redraw. The state is frozen (the map document deeply): an
// edit made behind the store's back throws instead of going unseen.
//
// The map document (`doc`: obstacles, bounds, vehicles, time budget) has an undo history:
// edit() changes it live (a drag in progress), commit() makes the change one undo step.

import { History } from './history.js';
import { clone } from './geom.js';

function deepFreeze(v) {
  if (v && typeof v === 'object' && !Object.isFrozen(v)) {
    Object.freeze(v);
    for (const k of Object.keys(v)) deepFreeze(v[k]);
  }
  return v;
}

export function createStore(initial) {
  const history = new History();
  history.reset(initial.doc);
  const subscribers = new Set();
  let state = Object.freeze({ ...initial, doc: deepFreeze(clone(initial.doc)), canUndo: false, canRedo: false });

  function set(patch) {
    const prev = state;
    if (patch.doc && patch.doc !== prev.doc) deepFreeze(patch.doc);
    state = Object.freeze({ ...prev, ...patch, canUndo: history.canUndo(), canRedo: history.canRedo() });
    for (const fn of subscribers) fn(state, prev);
  }

  // What a changed map does to the rest: flown paths no longer match it, and errors that named
  // one of its items may name something else now.
  const mapChanged = (doc) => ({
    stale: state.flights.length > 0,
    errorTarget: null,
    selError: null,
    mapError: null,
    sel: stillThere(state.sel, doc) ? state.sel : null,
  });
  const stillThere = (sel, doc) => !sel || (sel.kind === 'obstacle' ? !!doc.world.obstacles[sel.index] : !!doc.vehicles[sel.vehicle]);

  /** A copy of the map with `recipe` applied to it (recipe may be absent). */
  const changed = (recipe) => {
    const doc = clone(state.doc);
    recipe?.(doc);
    return doc;
  };

  const jump = (doc) => {
    if (doc) set({ ...mapChanged(doc), doc });
  };

  return {
    get: () => state,
    /** fn(state, previous) after every change; returns the unsubscribe function. */
    subscribe(fn) {
      subscribers.add(fn);
      return () => subscribers.delete(fn);
    },
    set,
    /** Change the map now without an undo step (a drag in progress). */
    edit(recipe, patch = {}) {
      set({ ...patch, doc: changed(recipe) });
    },
    /** Change the map (or not: recipe may be absent) and record it as one undo step. */
    commit(recipe, patch = {}) {
      const doc = changed(recipe);
      const differs = history.commit(doc);
      // Unchanged, the map keeps its identity: subscribers that watch it have nothing to redo.
      set(differs ? { ...mapChanged(doc), ...patch, doc } : patch);
    },
    /** A whole new map (a loaded scenario or file): an undo step too. */
    replace(doc, patch = {}) {
      history.commit(doc);
      set({ ...mapChanged(doc), ...patch, doc: clone(doc) });
    },
    undo: () => jump(history.undo()),
    redo: () => jump(history.redo()),
  };
}
