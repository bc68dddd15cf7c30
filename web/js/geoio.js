// The "Origin and GeoJSON" section: the map's origin (where its [0, 0] is on the earth, WGS84) and
// the GeoJSON import and export of its zones and fence (geojson.js says what maps to what).
//
// The origin is part of the map (`doc.origin`, an undo step like any edit): the fence is kept in
// metres and sent in latitude and longitude about it, so a map with a fence always has one (the
// import sets both at once, and clearing the origin is refused while the fence is there).

import { formatLatLon, originProblem } from './geo.js';
import { firstPosition, fromGeoJson, toGeoJson } from './geojson.js';
import { saveFile } from './io.js';

const plural = (n, one, many = `${one}s`) => `${n} ${n === 1 ? one : many}`;

/**
 * els: { section, lat, lon, importBtn, file, exportBtn, removeFence, msg };
 * replaceWorld(world, origin): the map's world replaced (origin set when given), as an undo step.
 */
export function installGeo(store, els, { replaceWorld }) {
  const say = (text, kind = 'muted') => {
    els.msg.textContent = text;
    els.msg.className = `small ${kind}`;
  };
  const mark = (bad) => {
    for (const f of els.section.querySelectorAll('.field')) f.classList.toggle('invalid', bad);
  };

  function show(doc) {
    const o = doc.origin;
    els.lat.value = o ? String(o.lat) : '';
    els.lon.value = o ? String(o.lon) : '';
    els.removeFence.hidden = !doc.world.fence;
    mark(false);
  }

  function readOrigin() {
    const [a, b] = [els.lat.value.trim(), els.lon.value.trim()];
    const doc = store.get().doc;
    if (a === '' && b === '') {
      if (!doc.origin) return;
      if (doc.world.fence) {
        say('The fence is placed on the earth by the origin: remove the fence before the origin.', 'error');
        show(doc);
        return;
      }
      store.commit((d) => { delete d.origin; });
      say('No origin: the map is in metres only, and requests carry no latitude or longitude.');
      return;
    }
    // Half an origin is one being typed: wait for the other half.
    if (a === '' || b === '') {
      say(`Give the ${a === '' ? 'latitude' : 'longitude'} too.`);
      return;
    }
    const o = { lat: Number(a), lon: Number(b) };
    const problem = originProblem(o);
    if (problem) {
      mark(true);
      say(`The origin: ${problem}.`, 'error');
      return;
    }
    mark(false);
    store.commit((d) => { d.origin = d.origin?.alt ? { ...o, alt: d.origin.alt } : o; });
    say(`Origin ${formatLatLon(o.lat, o.lon)}: requests carry it, and replies give latitude and longitude.`);
  }

  async function importFile() {
    const f = els.file.files[0];
    if (!f) return;
    els.file.value = '';
    let text;
    try {
      text = await f.text();
    } catch (e) {
      say(`Could not read ${f.name}: ${e.message}`, 'error');
      return;
    }
    let v;
    try {
      v = JSON.parse(text);
    } catch (e) {
      say(`${f.name} is not JSON: ${e.message}`, 'error');
      return;
    }
    try {
      importDocument(f.name, v);
    } catch (e) {
      // Not expected: geojson.js answers in words. Still a message, not a broken page.
      say(`${f.name} could not be imported: ${e.message}`, 'error');
    }
  }

  function importDocument(name, v) {
    let origin = store.get().doc.origin;
    let taken = '';
    if (!origin) {
      const p = firstPosition(v);
      const o = p && { lat: p[1], lon: p[0] };
      if (!o || originProblem(o)) {
        say(`${name}: no position [longitude, latitude] to take the origin from; set the origin first. The map is unchanged.`, 'error');
        return;
      }
      origin = o;
      taken = `No origin was set: the document's first position, ${formatLatLon(o.lat, o.lon)}, is the origin now. `;
    }
    const r = fromGeoJson(v, origin);
    if (r.problem) {
      say(`${name} is not a map of zones: ${r.problem}. The map is unchanged.`, 'error');
      return;
    }
    if (!r.obstacles.length && !r.fence) {
      say(`${name} holds no zone and no fence. The map is unchanged.`, 'error');
      return;
    }
    // The old bounds may not hold the new map; a fence bounds it (the service takes its box).
    replaceWorld({ obstacles: r.obstacles, bounds: null, ...(r.fence ? { fence: r.fence } : {}) }, origin);
    const { polygons, circles } = r.counts;
    const holes = r.obstacles.reduce((n, o) => n + (o.holes?.length || 0), 0);
    const parts = [`${plural(polygons, 'polygon zone')}${holes ? ` (${plural(holes, 'hole')})` : ''}`, plural(circles, 'circular zone')];
    say(`${taken}Imported ${name}: ${parts.join(', ')} and ${r.fence ? 'a fence' : 'no fence'}.`, 'ok');
  }

  function exportFile() {
    const doc = store.get().doc;
    if (!doc.origin) {
      say('Set the origin first: GeoJSON is in longitude and latitude, and the origin places the map on the earth.', 'error');
      return;
    }
    const { collection, skipped } = toGeoJson(doc.world, doc.origin);
    saveFile('hdwa-map.geojson', JSON.stringify(collection, null, 2), 'application/geo+json');
    const left = skipped ? `; ${plural(skipped, 'sensed obstacle')} left out (GeoJSON holds shapes)` : '';
    say(`Saved ${plural(collection.features.length, 'feature')} as hdwa-map.geojson${left}.`, 'ok');
  }

  els.lat.addEventListener('change', readOrigin);
  els.lon.addEventListener('change', readOrigin);
  els.importBtn.addEventListener('click', () => els.file.click());
  els.file.addEventListener('change', importFile);
  els.exportBtn.addEventListener('click', exportFile);
  els.removeFence.addEventListener('click', () => {
    store.commit((d) => { delete d.world.fence; });
    say('Fence removed (undo brings it back).');
  });
  const same = (a, b) => JSON.stringify(a ?? null) === JSON.stringify(b ?? null);
  store.subscribe((st, prev) => {
    els.removeFence.hidden = !st.doc.world.fence;
    // Only when it changed: another edit must not wipe an origin half typed.
    if (!same(st.doc.origin, prev.doc?.origin)) show(st.doc);
  });
  show(store.get().doc);
}
