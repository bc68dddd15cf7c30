// Drawing tools and editing on the map canvas: select / move / resize / rotate, pan, circle,
// rectangle, polygon, start and goal. A drag changes the map live (store.edit); its end is one
// undo step (store.commit).

import { DEG, angleTo, clone, dist, rectCorners, roundPt, round, translateObstacle } from './geom.js';
import { handlesFor, hitTest } from './picking.js';
import { isSensed } from './sensed.js';

export const TOOLS = {
  select: 'Select, move and resize (drag empty space to pan)',
  pan: 'Pan the map (the wheel zooms)',
  circle: 'Circle: press at the centre and drag the radius',
  rectangle: 'Rectangle: drag from corner to corner, then rotate with the round handle',
  polygon: 'Polygon: click the vertices, click the first one to close (Enter closes, Esc cancels)',
  start: 'Start: click to place, drag to aim the heading',
  goal: 'Goal: click to place, drag to set its radius',
};

/** The vehicle the Start and Goal tools place: the one whose start or goal is selected. */
const currentVehicle = (state) => state.sel?.vehicle ?? 0;

export function setTool(store, tool) {
  const d = store.get().draft;
  store.set({ tool, draft: d && d.type === 'polygon' && tool !== 'polygon' ? null : d });
}

export function closePolygon(store) {
  const d = store.get().draft;
  if (!d || d.type !== 'polygon') return;
  if (d.vertices.length < 3) {
    store.set({ draft: null });
    return;
  }
  const index = store.get().doc.world.obstacles.length;
  store.commit((doc) => { doc.world.obstacles.push({ type: 'polygon', vertices: d.vertices }); },
    { draft: null, sel: { kind: 'obstacle', index } });
}

/** Pointer and wheel input on the map. onWhy(id, index): a flown step was clicked. */
export function installTools(canvas, { store, cam, redraw, onWhy, onCoords }) {
  let drag = null; // what the current pointer drag does

  const screenOf = (ev) => {
    const r = canvas.getBoundingClientRect();
    return [ev.clientX - r.left, ev.clientY - r.top];
  };

  canvas.addEventListener('contextmenu', (ev) => ev.preventDefault());

  canvas.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    cam.zoomAt(screenOf(ev), Math.exp(-ev.deltaY * 0.0015));
    redraw();
  }, { passive: false });

  canvas.addEventListener('pointerdown', (ev) => {
    const s = screenOf(ev);
    canvas.setPointerCapture(ev.pointerId);
    if (ev.button === 1 || ev.button === 2 || store.get().tool === 'pan') {
      drag = { type: 'pan', last: s };
      return;
    }
    if (ev.button !== 0) return;
    drag = startDrag(store, cam, s, cam.toWorld(s), onWhy);
  });

  canvas.addEventListener('pointermove', (ev) => {
    const s = screenOf(ev);
    const w = cam.toWorld(s);
    onCoords(w);
    const d = store.get().draft;
    if (d && d.type === 'polygon') store.set({ draft: { ...d, hover: w } });
    if (!drag) {
      canvas.style.cursor = cursorAt(store.get(), cam, s);
      return;
    }
    if (drag.type === 'pan') {
      cam.panBy(s[0] - drag.last[0], s[1] - drag.last[1]);
      drag.last = s;
      drag.moved = true;
      redraw();
    } else {
      drag.moved = drag.moved || Math.hypot(s[0] - drag.s0[0], s[1] - drag.s0[1]) > 3;
      if (drag.moved) drag.move?.(w, ev);
    }
  });

  const finish = (ev) => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (canvas.hasPointerCapture(ev.pointerId)) canvas.releasePointerCapture(ev.pointerId);
    if (d.type === 'pan') {
      if (!d.moved && store.get().tool === 'select' && d.deselect) store.set({ sel: null });
    } else {
      d.end?.(d.moved);
    }
  };
  canvas.addEventListener('pointerup', finish);
  canvas.addEventListener('pointercancel', finish);
}

function cursorAt(state, cam, s) {
  if (state.tool === 'pan') return 'grab';
  if (state.tool !== 'select') return 'crosshair';
  const h = hitTest(state, cam, s);
  if (!h) return 'grab';
  if (h.kind === 'handle') return h.handle.id === 'rotate' || h.handle.id === 'heading' ? 'alias' : 'crosshair';
  if (h.kind === 'trajectory') return 'help';
  if (h.kind === 'obstacle' && isSensed(state.doc.world.obstacles[h.index])) return 'pointer';
  return 'move';
}

/** Begin a left-button drag for the active tool; returns the drag's { move, end } behaviour. */
function startDrag(store, cam, s, w, onWhy) {
  const state = store.get();
  const base = { s0: s, w0: w, moved: false };
  const commit = () => store.commit();

  if (state.tool === 'circle' || state.tool === 'rectangle') {
    const circle = state.tool === 'circle';
    let o = circle ? { type: 'circle', center: roundPt(w, 2), radius: 0 } : { type: 'rectangle', center: roundPt(w, 2), size: [0, 0], rotation: 0 };
    store.set({ draft: { type: 'shape', shape: o } });
    return {
      ...base,
      move: (p) => {
        o = circle ? { ...o, radius: round(dist(o.center, p), 2) } : {
          ...o,
          center: roundPt([(w[0] + p[0]) / 2, (w[1] + p[1]) / 2], 2),
          size: [round(Math.abs(p[0] - w[0]), 2), round(Math.abs(p[1] - w[1]), 2)],
        };
        store.set({ draft: { type: 'shape', shape: o } });
      },
      end: () => {
        // A click rather than a drag: a 5 m circle, a 10 x 6 m block.
        if (circle && o.radius * cam.scale < 3) o = { ...o, radius: 5 };
        if (!circle && Math.min(...o.size) * cam.scale < 3) o = { ...o, size: [10, 6] };
        const index = store.get().doc.world.obstacles.length;
        store.commit((doc) => { doc.world.obstacles.push(o); }, { draft: null, sel: { kind: 'obstacle', index } });
      },
    };
  }
  if (state.tool === 'polygon') {
    polygonClick(store, cam, s, w);
    return null;
  }
  if (state.tool === 'start' || state.tool === 'goal') {
    const v = currentVehicle(state);
    const kind = state.tool;
    store.edit((doc) => { doc.vehicles[v][kind].position = roundPt(w, 2); }, { sel: { kind, vehicle: v } });
    const move = kind === 'start'
      ? (p) => store.edit((doc) => { const st = doc.vehicles[v].start; st.heading = round(angleTo(st.position, p), 4); })
      : (p) => store.edit((doc) => { const g = doc.vehicles[v].goal; g.radius = Math.max(0.5, round(dist(g.position, p), 2)); });
    return { ...base, move, end: commit };
  }

  // The select tool.
  const hit = hitTest(state, cam, s);
  if (!hit) return { type: 'pan', last: s, deselect: true };
  if (hit.kind === 'trajectory') {
    onWhy(hit.id, hit.index);
    return null;
  }
  if (hit.kind === 'handle') return handleDrag(store, hit.handle, base, commit);
  const sel = hit.kind === 'obstacle' ? { kind: 'obstacle', index: hit.index } : { kind: hit.kind, vehicle: hit.vehicle };
  store.set({ sel });
  // A sensed obstacle is selected (to delete it) but stays where the sensor put it: the drag pans.
  if (hit.kind === 'obstacle' && isSensed(state.doc.world.obstacles[hit.index])) return { type: 'pan', last: s };
  // Move the whole item by the drag.
  const item = (doc) => (hit.kind === 'obstacle' ? doc.world.obstacles[hit.index] : doc.vehicles[hit.vehicle][hit.kind]);
  const orig = clone(item(state.doc));
  return {
    ...base,
    move: (p) => {
      const dx = p[0] - w[0];
      const dy = p[1] - w[1];
      store.edit((doc) => {
        if (hit.kind === 'obstacle') {
          const o = clone(orig);
          translateObstacle(o, dx, dy);
          if (o.center) o.center = roundPt(o.center, 2);
          if (o.vertices) o.vertices = o.vertices.map((v) => roundPt(v, 2));
          if (o.holes) o.holes = o.holes.map((h) => h.map((v) => roundPt(v, 2)));
          doc.world.obstacles[hit.index] = o;
        } else {
          item(doc).position = roundPt([orig.position[0] + dx, orig.position[1] + dy], 2);
        }
      });
    },
    end: commit,
  };
}

function handleDrag(store, h, base, commit) {
  const sel = store.get().sel;
  const obstacle = (doc) => doc.world.obstacles[sel.index];
  let move;
  if (h.id === 'heading') {
    move = (p) => (doc) => { const st = doc.vehicles[sel.vehicle].start; st.heading = round(angleTo(st.position, p), 4); };
  } else if (h.id === 'goalRadius') {
    move = (p) => (doc) => { const g = doc.vehicles[sel.vehicle].goal; g.radius = Math.max(0.5, round(dist(g.position, p), 2)); };
  } else if (h.id === 'radius') {
    move = (p) => (doc) => { const o = obstacle(doc); o.radius = Math.max(0.1, round(dist(o.center, p), 2)); };
  } else if (h.id === 'vertex') {
    // A vertex of the outline, or of hole h.ring.
    move = (p) => (doc) => {
      const o = obstacle(doc);
      (h.ring === undefined ? o.vertices : o.holes[h.ring])[h.i] = roundPt(p, 2);
    };
  } else if (h.id === 'rotate') {
    move = (p, ev) => (doc) => {
      const o = obstacle(doc);
      let a = angleTo(o.center, p);
      if (ev.shiftKey) a = Math.round(a / (15 * DEG)) * 15 * DEG;
      o.rotation = round(a, 4);
    };
  } else if (h.id === 'corner') {
    const o0 = obstacle(store.get().doc);
    const q = rectCorners(o0)[(h.i + 2) % 4]; // the opposite corner stays put
    const c = Math.cos(o0.rotation || 0);
    const sn = Math.sin(o0.rotation || 0);
    move = (p) => (doc) => {
      const o = obstacle(doc);
      const dx = p[0] - q[0];
      const dy = p[1] - q[1];
      o.size = [Math.max(0.1, round(Math.abs(dx * c + dy * sn), 2)), Math.max(0.1, round(Math.abs(-dx * sn + dy * c), 2))];
      o.center = roundPt([(p[0] + q[0]) / 2, (p[1] + q[1]) / 2], 2);
    };
  }
  return { ...base, move: (p, ev) => store.edit(move(p, ev)), end: commit };
}

function polygonClick(store, cam, s, w) {
  const d = store.get().draft;
  if (!d || d.type !== 'polygon') {
    store.set({ draft: { type: 'polygon', vertices: [roundPt(w, 2)], hover: w } });
    return;
  }
  const first = cam.toScreen(d.vertices[0]);
  if (d.vertices.length >= 3 && Math.hypot(first[0] - s[0], first[1] - s[1]) <= 10) {
    closePolygon(store);
    return;
  }
  store.set({ draft: { ...d, vertices: [...d.vertices, roundPt(w, 2)] } });
}
