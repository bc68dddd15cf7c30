// GeoJSON (RFC 7946: [longitude, latitude] positions, rings closed on their first position) in and
// out of the map, read the way the service reads `world.geojson` (src/api/geojson.rs):
//
// - a Polygon or MultiPolygon is a no-fly zone: a polygon obstacle, its holes (free space) the
//   obstacle's `holes`;
// - a Point with properties.radius (m) is a circular zone;
// - a Polygon with properties.kind "inclusion" is the fence the vehicle stays inside (one per map;
//   holes in it are zones).
//
// The map stays in metres (geo.js converts about the map's origin); only the fence goes back to
// the service as GeoJSON (request.js), the one thing the request's obstacles cannot say.
// Pure functions; a bad document gives { problem } in words, naming where, never an exception.

import { originProblem, tangentAt } from './geo.js';
import { rectCorners, round } from './geom.js';

/** Farthest a position may lie from the origin, m: the service's (src/api/located.rs). */
export const MAX_RANGE = 100000;

/** Why a document is refused, at a path: thrown inside this module, caught at its edges. */
class Refused extends Error {
  constructor(path, why) {
    super(path ? `${path}: ${why}` : why);
  }
}

const at = (path, key) => (path ? `${path}.${key}` : String(key));
const isObject = (v) => !!v && typeof v === 'object' && !Array.isArray(v);

/**
 * The zones and fence of a GeoJSON document (a FeatureCollection, a Feature or a geometry) in
 * metres about `origin`: { obstacles, fence (a ring of [x, y], or null), counts: { polygons,
 * circles } } or { problem }.
 */
export function fromGeoJson(doc, origin) {
  try {
    const out = { obstacles: [], fence: null, fenceAt: null };
    object(doc, tangentAt(origin), '', out);
    const count = (type) => out.obstacles.filter((o) => o.type === type).length;
    return { obstacles: out.obstacles, fence: out.fence, counts: { polygons: count('polygon'), circles: count('circle') } };
  } catch (e) {
    if (e instanceof Refused) return { problem: e.message };
    throw e;
  }
}

function kind(v, path) {
  if (!isObject(v)) throw new Refused(path, 'a GeoJSON object (a FeatureCollection, a Feature or a geometry) was expected');
  if (typeof v.type !== 'string') throw new Refused(at(path, 'type'), 'a GeoJSON object names its type (FeatureCollection, Feature, Polygon, ...)');
  return v.type;
}

function object(v, t, path, out) {
  const type = kind(v, path);
  if (type === 'FeatureCollection') {
    if (!Array.isArray(v.features)) throw new Refused(at(path, 'features'), 'a FeatureCollection holds a list of features');
    v.features.forEach((f, i) => {
      const p = at(path, `features.${i}`);
      if (kind(f, p) !== 'Feature') throw new Refused(at(p, 'type'), "a FeatureCollection's members are Features");
      object(f, t, p, out);
    });
  } else if (type === 'Feature') {
    const props = v.properties ?? null;
    if (props !== null && !isObject(props)) throw new Refused(at(path, 'properties'), 'must be an object or null');
    // A feature without a geometry (null) is allowed and holds nothing.
    if (v.geometry !== null && v.geometry !== undefined) geometry(v.geometry, props, t, path, at(path, 'geometry'), out);
  } else {
    geometry(v, null, t, path, path, out);
  }
}

/** One geometry at `path`, with its feature's properties (the feature at `feature`). */
function geometry(g, props, t, feature, path, out) {
  const type = kind(g, path);
  const coords = () => {
    if (g.coordinates === undefined) throw new Refused(at(path, 'coordinates'), 'missing');
    return g.coordinates;
  };
  const k = props?.kind;
  if (k !== undefined && k !== 'inclusion' && k !== 'exclusion') {
    throw new Refused(at(feature, 'properties.kind'), 'is "inclusion" (a fence to stay inside) or "exclusion" (a no-fly zone, the default)');
  }
  const inclusion = k === 'inclusion';
  if (type === 'Polygon') {
    polygon(coords(), inclusion, t, at(path, 'coordinates'), out);
  } else if (type === 'MultiPolygon') {
    const parts = coords();
    if (!Array.isArray(parts)) throw new Refused(at(path, 'coordinates'), "a MultiPolygon's coordinates are a list of polygons");
    parts.forEach((p, i) => polygon(p, inclusion, t, at(path, `coordinates.${i}`), out));
  } else if (type === 'Point') {
    if (inclusion) throw new Refused(at(feature, 'properties.kind'), 'a fence is a Polygon');
    const center = position(coords(), t, at(path, 'coordinates'));
    const radius = props?.radius;
    if (typeof radius !== 'number' || !Number.isFinite(radius) || radius <= 0) {
      throw new Refused(at(feature, 'properties.radius'), 'a Point is a zone with a radius: give the Feature properties.radius, m, above 0');
    }
    out.obstacles.push({ type: 'circle', center, radius });
  } else if (type === 'GeometryCollection') {
    if (!Array.isArray(g.geometries)) throw new Refused(at(path, 'geometries'), 'a GeometryCollection holds a list of geometries');
    g.geometries.forEach((m, i) => geometry(m, props, t, feature, at(path, `geometries.${i}`), out));
  } else {
    throw new Refused(at(path, 'type'), `a ${type} is not a zone: zones are Polygon, MultiPolygon and Point (with properties.radius)`);
  }
}

/** A polygon's rings: the first its outline, the rest its holes. */
function polygon(v, inclusion, t, path, out) {
  if (!Array.isArray(v)) throw new Refused(path, "a polygon's coordinates are a list of linear rings");
  if (!v.length) throw new Refused(path, 'a polygon needs its outer ring');
  const [outer, ...holes] = v.map((r, k) => ring(r, t, at(path, k)));
  if (inclusion) {
    if (out.fence) throw new Refused(path, `a second inclusion fence: one fence per map (the first is at ${out.fenceAt})`);
    out.fence = outer;
    out.fenceAt = path;
    // Holes in a fence are places to keep out of, as the service reads them.
    for (const h of holes) out.obstacles.push({ type: 'polygon', vertices: h });
  } else {
    out.obstacles.push(holes.length ? { type: 'polygon', vertices: outer, holes } : { type: 'polygon', vertices: outer });
  }
}

/** A linear ring: four or more positions, the last the first again; local, without the repeat. */
function ring(v, t, path) {
  if (!Array.isArray(v)) throw new Refused(path, 'a linear ring is a list of positions');
  if (v.length < 4) throw new Refused(path, `a linear ring has 4 or more positions (a triangle closes on its first), got ${v.length}`);
  const [a, b] = [v[0], v[v.length - 1]];
  if (!Array.isArray(a) || !Array.isArray(b) || a.length !== b.length || a.some((x, i) => x !== b[i])) {
    throw new Refused(path, 'a linear ring ends on its first position (RFC 7946, 3.1.6)');
  }
  return v.slice(0, -1).map((p, i) => position(p, t, at(path, i)));
}

/** A GeoJSON position, [longitude, latitude] (an altitude after them is allowed and not used),
 * as local [x, y] to a tenth of a millimetre. */
function position(v, t, path) {
  if (!Array.isArray(v) || (v.length !== 2 && v.length !== 3) || v.some((x) => typeof x !== 'number' || !Number.isFinite(x))) {
    throw new Refused(path, 'a position is [longitude, latitude] in degrees (an altitude may follow)');
  }
  const [lon, lat] = v;
  if (lon < -180 || lon > 180) throw new Refused(at(path, 0), `a longitude is -180 to 180 degrees, got ${lon}`);
  if (lat < -90 || lat > 90) throw new Refused(at(path, 1), `a latitude is -90 to 90 degrees, got ${lat}`);
  return local(t, lat, lon, path);
}

/** The local position of a latitude and longitude, refused beyond MAX_RANGE or on the far side of
 * the earth (where the plane would fold it onto a near point), as the service does. */
function local(t, lat, lon, path) {
  const [n, e, d] = t.ned(lat, lon, t.origin.alt);
  const range = Math.max(Math.hypot(n, e), d);
  if (range > MAX_RANGE) {
    throw new Refused(path, `lies ${(range / 1000).toFixed(0)} km from the origin, beyond the ${MAX_RANGE / 1000} km the local plane is good for: put the origin nearer`);
  }
  return [round(n, 4), round(e, 4)];
}

/** The document's first position, [longitude, latitude], or null: where an origin can come from. */
export function firstPosition(v) {
  if (Array.isArray(v)) {
    if (v.length >= 2 && typeof v[0] === 'number' && typeof v[1] === 'number') return v;
    for (const x of v) {
      const p = firstPosition(x);
      if (p) return p;
    }
    return null;
  }
  if (!isObject(v)) return null;
  for (const key of ['features', 'geometry', 'geometries', 'coordinates']) {
    const p = key in v ? firstPosition(v[key]) : null;
    if (p) return p;
  }
  return null;
}

// ---- Out: the map as GeoJSON ----

/** Degrees to nine decimals: a tenth of a millimetre. */
const deg = (v) => Math.round(v * 1e9) / 1e9;

const lonLat = (t, p) => {
  const [lat, lon] = t.latLon(p);
  return [deg(lon), deg(lat)];
};

/** Twice the signed area of a ring of [lon, lat]: positive when it turns counterclockwise. */
const turning = (r) => r.reduce((s, p, i) => {
  const q = r[(i + 1) % r.length];
  return s + p[0] * q[1] - q[0] * p[1];
}, 0);

/** A ring of local points as a closed GeoJSON ring, turned as RFC 7946 (3.1.6) has it: an outline
 * counterclockwise, a hole clockwise. A ring turned the other way keeps its first position. */
function closedRing(t, pts, outline) {
  let r = pts.map((p) => lonLat(t, p));
  if (outline ? turning(r) < 0 : turning(r) > 0) r = [r[0], ...r.slice(1).reverse()];
  return [...r, [...r[0]]];
}

const polygonOf = (t, outline, holes) => ({
  type: 'Polygon', coordinates: [closedRing(t, outline, true), ...holes.map((h) => closedRing(t, h, false))],
});

/** The fence (a ring of local [x, y]) as the inclusion Polygon Feature the service reads. */
export function fenceFeature(fence, origin) {
  return { type: 'Feature', properties: { kind: 'inclusion' }, geometry: polygonOf(tangentAt(origin), fence, []) };
}

/**
 * The map's world as a FeatureCollection about `origin`: circles as Points with properties.radius,
 * rectangles and polygons as Polygons (holes kept), the fence as an inclusion Polygon, last.
 * Sensed obstacles (grids, scans, points) are not shapes and are left out; a moving obstacle is
 * written where it starts. Returns { collection, skipped } (how many were left out).
 */
export function toGeoJson(world, origin) {
  const t = tangentAt(origin);
  const features = [];
  let skipped = 0;
  const zone = (geometry, extra = {}) => features.push({ type: 'Feature', properties: { kind: 'exclusion', ...extra }, geometry });
  for (const o of world.obstacles) {
    if (o.type === 'circle') zone({ type: 'Point', coordinates: lonLat(t, o.center) }, { radius: o.radius });
    else if (o.type === 'rectangle') zone(polygonOf(t, rectCorners(o), []));
    else if (o.type === 'polygon') zone(polygonOf(t, o.vertices, o.holes || []));
    else skipped += 1;
  }
  if (world.fence) features.push(fenceFeature(world.fence, origin));
  return { collection: { type: 'FeatureCollection', features }, skipped };
}

// ---- A request in latitude and longitude ----

/**
 * A request as the page keeps it, in metres, read as the service reads one (src/api/located.rs):
 * with `origin`, each { lat, lon } position becomes [x, y], and world.geojson's zones join
 * world.obstacles (its fence comes back apart). Returns { request, origin, fence } (origin and
 * fence null when it has none) or { problem }. A request in metres comes back as it was.
 */
export function localizeRequest(r) {
  if (!isObject(r)) return { request: r, origin: null, fence: null };
  try {
    let origin = null;
    if (r.origin !== undefined) {
      const problem = originProblem(r.origin);
      if (problem) throw new Refused('origin', problem);
      origin = r.origin.alt ? { lat: r.origin.lat, lon: r.origin.lon, alt: r.origin.alt } : { lat: r.origin.lat, lon: r.origin.lon };
    }
    const t = origin && tangentAt(origin);
    const { origin: _, ...rest } = r;
    let doc = null;
    if (isObject(rest.world) && rest.world.geojson !== undefined) {
      const { geojson, ...w } = rest.world;
      doc = geojson;
      rest.world = w;
    }
    const request = positions(rest, t, '');
    let fence = null;
    if (doc !== null) {
      if (!origin) throw new Refused('world.geojson', 'GeoJSON is in longitude and latitude: give the request an origin ({"lat": deg, "lon": deg})');
      const z = fromGeoJson(doc, origin);
      if (z.problem) throw new Refused('world.geojson', z.problem);
      const given = Array.isArray(request.world.obstacles) ? request.world.obstacles : [];
      request.world = { ...request.world, obstacles: [...given, ...z.obstacles] };
      fence = z.fence;
    }
    return { request, origin, fence };
  } catch (e) {
    if (e instanceof Refused) return { problem: e.message };
    throw e;
  }
}

/** v with each { lat, lon } under it as [x, y] (v itself when it holds none). */
function positions(v, t, path) {
  if (Array.isArray(v)) {
    if (typeof v[0] === 'number') return v; // a position in metres, or a grid's cells
    let changed = false;
    const out = v.map((x, i) => {
      const y = positions(x, t, at(path, i));
      changed ||= y !== x;
      return y;
    });
    return changed ? out : v;
  }
  if (!isObject(v)) return v;
  if ('lat' in v || 'lon' in v) return latLonPosition(v, t, path);
  let changed = false;
  const out = {};
  for (const [k, x] of Object.entries(v)) {
    out[k] = positions(x, t, at(path, k));
    changed ||= out[k] !== x;
  }
  return changed ? out : v;
}

function latLonPosition(v, t, path) {
  const extra = Object.keys(v).find((k) => k !== 'lat' && k !== 'lon');
  if (extra) throw new Refused(at(path, extra), 'a position in latitude and longitude is {"lat": deg, "lon": deg} and nothing else');
  if (typeof v.lat !== 'number' || typeof v.lon !== 'number') throw new Refused(path, 'a position needs both lat and lon, in degrees');
  if (!(v.lat >= -90 && v.lat <= 90)) throw new Refused(at(path, 'lat'), `a latitude is -90 to 90 degrees, got ${v.lat}`);
  if (!(v.lon >= -180 && v.lon <= 180)) throw new Refused(at(path, 'lon'), `a longitude is -180 to 180 degrees, got ${v.lon}`);
  if (!t) throw new Refused(path, 'a position in latitude and longitude needs the request\'s origin ({"lat": deg, "lon": deg})');
  return local(t, v.lat, v.lon, path);
}
