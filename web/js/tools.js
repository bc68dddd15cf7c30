// Drawing tools and editing on the map canvas: select / move / resize / rotate, pan, circle,
// rectangle, polygon, start and goal. Every finished edit is one undo step (app.commit()).

import {
  DEG, angleTo, clone, dirOf, dist, hitObstacle, rectCorners, roundPt, round, translateObstacle,
} from './geom.js';

export const TOOLS = {
  select: 'Select, move and resize (drag empty space to pan)',
  pan: 'Pan the map (the wheel zooms)',
  circle: 'Circle: press at the centre and drag the radius',
  rectangle: 'Rectangle: drag from corner to corner, then rotate with the round handle',
  polygon: 'Polygon: click the vertices, click the first one to close (Enter closes, Esc cancels)',
  start: 'Start: click to place, drag to aim the heading',
  goal: 'Goal: click to place, drag to set its radius',
};

const HANDLE_PX = 7;

/** Length of the start's heading arrow, in metres. */
export const arrowLength = (app) => Math.max(app.vehicleRadius() * 3, 40 / app.cam.scale);

/** Handles of the selected item: [{ id, i?, p: world point }]. */
export function handlesFor(app) {
  const s = app.sel;
  if (!s) return [];
  if (s.kind === 'start') {
    const st = app.doc.start;
    const d = dirOf(st.heading);
    const L = arrowLength(app);
    return [{ id: 'heading', p: [st.position[0] + d[0] * L, st.position[1] + d[1] * L] }];
  }
  if (s.kind === 'goal') {
    const g = app.doc.goal;
    return [{ id: 'goalRadius', p: [g.position[0], g.position[1] + g.radius] }];
  }
  const o = app.doc.world.obstacles[s.index];
  if (!o) return [];
  if (o.type === 'circle') return [{ id: 'radius', p: [o.center[0], o.center[1] + o.radius] }];
  if (o.type === 'polygon') return o.vertices.map((p, i) => ({ id: 'vertex', i, p }));
  const hs = rectCorners(o).map((p, i) => ({ id: 'corner', i, p }));
  const d = dirOf(o.rotation || 0);
  const L = o.size[0] / 2 + 24 / app.cam.scale;
  hs.push({ id: 'rotate', p: [o.center[0] + d[0] * L, o.center[1] + d[1] * L] });
  return hs;
}

/** What is under screen point s: a handle, the start, the goal, a trajectory point or an obstacle. */
export function hitTest(app, s) {
  const cam = app.cam;
  const w = cam.toWorld(s);
  const tol = HANDLE_PX / cam.scale;
  for (const h of handlesFor(app)) {
    const hp = cam.toScreen(h.p);
    if (Math.hypot(hp[0] - s[0], hp[1] - s[1]) <= HANDLE_PX + 2) return { kind: 'handle', handle: h };
  }
  if (dist(w, app.doc.start.position) <= Math.max(app.vehicleRadius(), tol * 1.5)) return { kind: 'start' };
  if (dist(w, app.doc.goal.position) <= Math.max(app.doc.goal.radius, tol)) return { kind: 'goal' };
  const tp = app.trajectoryPointAt(s);
  if (tp) return { kind: 'trajectory', ...tp };
  const obs = app.doc.world.obstacles;
  for (let i = obs.length - 1; i >= 0; i--) {
    if (hitObstacle(obs[i], w, tol)) return { kind: 'obstacle', index: i };
  }
  return null;
}

export function installTools(app) {
  const canvas = app.canvas;
  let drag = null; // what the current pointer drag does

  const screenOf = (ev) => {
    const r = canvas.getBoundingClientRect();
    return [ev.clientX - r.left, ev.clientY - r.top];
  };

  canvas.addEventListener('contextmenu', (ev) => ev.preventDefault());

  canvas.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    app.cam.zoomAt(screenOf(ev), Math.exp(-ev.deltaY * 0.0015));
    app.redraw();
  }, { passive: false });

  canvas.addEventListener('pointerdown', (ev) => {
    const s = screenOf(ev);
    const w = app.cam.toWorld(s);
    canvas.setPointerCapture(ev.pointerId);
    if (ev.button === 1 || ev.button === 2 || app.tool === 'pan') {
      drag = { type: 'pan', last: s };
      return;
    }
    if (ev.button !== 0) return;
    drag = startDrag(app, s, w, ev);
    app.redraw();
  });

  canvas.addEventListener('pointermove', (ev) => {
    const s = screenOf(ev);
    const w = app.cam.toWorld(s);
    app.showCoords(w);
    if (app.draft && app.draft.type === 'polygon') {
      app.draft.hover = w;
      app.redraw();
    }
    if (!drag) {
      updateCursor(app, s);
      return;
    }
    if (drag.type === 'pan') {
      app.cam.panBy(s[0] - drag.last[0], s[1] - drag.last[1]);
      drag.last = s;
      drag.moved = true;
    } else {
      drag.moved = drag.moved || Math.hypot(s[0] - drag.s0[0], s[1] - drag.s0[1]) > 3;
      if (drag.moved) drag.move?.(w, ev);
    }
    app.redraw();
  });

  const finish = (ev) => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (canvas.hasPointerCapture(ev.pointerId)) canvas.releasePointerCapture(ev.pointerId);
    if (d.type === 'pan') {
      if (!d.moved && app.tool === 'select' && d.deselect) app.select(null);
    } else {
      d.end?.(d.moved);
    }
    app.redraw();
  };
  canvas.addEventListener('pointerup', finish);
  canvas.addEventListener('pointercancel', finish);
}

function updateCursor(app, s) {
  let c = 'default';
  if (app.tool === 'pan') c = 'grab';
  else if (app.tool === 'select') {
    const h = hitTest(app, s);
    if (!h) c = 'grab';
    else if (h.kind === 'handle') c = h.handle.id === 'rotate' || h.handle.id === 'heading' ? 'alias' : 'crosshair';
    else if (h.kind === 'trajectory') c = 'help';
    else c = 'move';
  } else c = 'crosshair';
  app.canvas.style.cursor = c;
}

/** Begin a left-button drag for the active tool; returns the drag's { move, end } behaviour. */
function startDrag(app, s, w, ev) {
  const doc = app.doc;
  const base = { s0: s, w0: w, moved: false };
  const commit = (moved) => { if (moved !== false) app.commit(); };

  if (app.tool === 'circle') {
    const o = { type: 'circle', center: roundPt(w, 2), radius: 0 };
    app.draft = { type: 'shape', shape: o };
    return {
      ...base,
      move: (p) => { o.radius = round(dist(o.center, p), 2); },
      end: () => {
        app.draft = null;
        if (o.radius * app.cam.scale < 3) o.radius = 5; // a click: a 5 m circle
        doc.world.obstacles.push(o);
        app.select({ kind: 'obstacle', index: doc.world.obstacles.length - 1 });
        app.commit();
      },
    };
  }
  if (app.tool === 'rectangle') {
    const o = { type: 'rectangle', center: roundPt(w, 2), size: [0, 0], rotation: 0 };
    app.draft = { type: 'shape', shape: o };
    return {
      ...base,
      move: (p) => {
        o.center = roundPt([(w[0] + p[0]) / 2, (w[1] + p[1]) / 2], 2);
        o.size = [round(Math.abs(p[0] - w[0]), 2), round(Math.abs(p[1] - w[1]), 2)];
      },
      end: () => {
        app.draft = null;
        if (Math.min(...o.size) * app.cam.scale < 3) o.size = [10, 6]; // a click: a 10 x 6 m block
        doc.world.obstacles.push(o);
        app.select({ kind: 'obstacle', index: doc.world.obstacles.length - 1 });
        app.commit();
      },
    };
  }
  if (app.tool === 'polygon') {
    polygonClick(app, s, w);
    return null;
  }
  if (app.tool === 'start') {
    doc.start.position = roundPt(w, 2);
    app.select({ kind: 'start' });
    return { ...base, move: (p) => { doc.start.heading = round(angleTo(doc.start.position, p), 4); }, end: () => app.commit() };
  }
  if (app.tool === 'goal') {
    doc.goal.position = roundPt(w, 2);
    app.select({ kind: 'goal' });
    return {
      ...base,
      move: (p) => { doc.goal.radius = Math.max(0.5, round(dist(doc.goal.position, p), 2)); },
      end: () => app.commit(),
    };
  }

  // The select tool.
  const hit = hitTest(app, s);
  if (!hit) return { type: 'pan', last: s, deselect: true };
  if (hit.kind === 'trajectory') {
    app.whyAt(hit.mode, hit.index);
    return null;
  }
  if (hit.kind === 'handle') return handleDrag(app, hit.handle, base, commit, ev);
  app.select(hit.kind === 'obstacle' ? { kind: 'obstacle', index: hit.index } : { kind: hit.kind });
  // Move the whole item by the drag.
  const orig = clone(hit.kind === 'obstacle' ? doc.world.obstacles[hit.index] : doc[hit.kind]);
  return {
    ...base,
    move: (p) => {
      const dx = p[0] - w[0];
      const dy = p[1] - w[1];
      if (hit.kind === 'obstacle') {
        const o = clone(orig);
        translateObstacle(o, dx, dy);
        if (o.center) o.center = roundPt(o.center, 2);
        if (o.vertices) o.vertices = o.vertices.map((v) => roundPt(v, 2));
        doc.world.obstacles[hit.index] = o;
      } else {
        doc[hit.kind].position = roundPt([orig.position[0] + dx, orig.position[1] + dy], 2);
      }
    },
    end: commit,
  };
}

function handleDrag(app, h, base, commit) {
  const doc = app.doc;
  const sel = app.sel;
  const o = sel.kind === 'obstacle' ? doc.world.obstacles[sel.index] : null;
  let move;
  if (h.id === 'heading') move = (p) => { doc.start.heading = round(angleTo(doc.start.position, p), 4); };
  else if (h.id === 'goalRadius') move = (p) => { doc.goal.radius = Math.max(0.5, round(dist(doc.goal.position, p), 2)); };
  else if (h.id === 'radius') move = (p) => { o.radius = Math.max(0.1, round(dist(o.center, p), 2)); };
  else if (h.id === 'vertex') move = (p) => { o.vertices[h.i] = roundPt(p, 2); };
  else if (h.id === 'rotate') {
    move = (p, ev) => {
      let a = angleTo(o.center, p);
      if (ev.shiftKey) a = Math.round(a / (15 * DEG)) * 15 * DEG;
      o.rotation = round(a, 4);
    };
  } else if (h.id === 'corner') {
    const q = rectCorners(o)[(h.i + 2) % 4]; // the opposite corner stays put
    const c = Math.cos(o.rotation || 0);
    const sn = Math.sin(o.rotation || 0);
    move = (p) => {
      const dx = p[0] - q[0];
      const dy = p[1] - q[1];
      o.size = [Math.max(0.1, round(Math.abs(dx * c + dy * sn), 2)), Math.max(0.1, round(Math.abs(-dx * sn + dy * c), 2))];
      o.center = roundPt([(p[0] + q[0]) / 2, (p[1] + q[1]) / 2], 2);
    };
  }
  return { ...base, move, end: commit };
}

function polygonClick(app, s, w) {
  const d = app.draft;
  if (!d || d.type !== 'polygon') {
    app.draft = { type: 'polygon', vertices: [roundPt(w, 2)], hover: w };
    return;
  }
  const first = app.cam.toScreen(d.vertices[0]);
  if (d.vertices.length >= 3 && Math.hypot(first[0] - s[0], first[1] - s[1]) <= 10) {
    closePolygon(app);
    return;
  }
  d.vertices.push(roundPt(w, 2));
}

export function closePolygon(app) {
  const d = app.draft;
  if (!d || d.type !== 'polygon') return;
  app.draft = null;
  if (d.vertices.length < 3) {
    app.redraw();
    return;
  }
  app.doc.world.obstacles.push({ type: 'polygon', vertices: d.vertices });
  app.select({ kind: 'obstacle', index: app.doc.world.obstacles.length - 1 });
  app.commit();
}
