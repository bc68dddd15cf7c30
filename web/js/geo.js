// WGS84 latitude and longitude against the map's frame, the service's local frame: the plane
// tangent to the ellipsoid at an origin, x north and y east (m).
//
// This mirrors src/geo.rs, formula for formula, so that a zone the page converts lands where the
// service would put it: a geodetic point goes to earth-centred earth-fixed (ECEF) coordinates and
// from there, rotated about the origin, to north-east-down (NED), exactly (no flat-earth series).
// The service plans at the origin's height, so a latitude and longitude stand for the point at that
// height, and a local [x, y] for the point at that height whose NED north and east they are (found
// by iterating the down coordinate). Both ways agree to well under a millimetre within 100 km.

/** WGS84 semi-major axis, m, and flattening. */
export const A = 6378137;
export const F = 1 / 298.257223563;
/** First eccentricity squared. */
const E2 = F * (2 - F);
const RAD = Math.PI / 180;

/** ECEF coordinates (m) of a geodetic point, angles in degrees. */
export function geodeticToEcef(lat, lon, h) {
  const [sl, cl] = [Math.sin(lat * RAD), Math.cos(lat * RAD)];
  const [so, co] = [Math.sin(lon * RAD), Math.cos(lon * RAD)];
  const n = A / Math.sqrt(1 - E2 * sl * sl);
  return [(n + h) * cl * co, (n + h) * cl * so, (n * (1 - E2) + h) * sl];
}

/** [latitude, longitude] (degrees) and height (m) of an ECEF point. The latitude is iterated (each
 * pass shrinks its error by about e^2, 1/150) until it stops changing; near the poles the height is
 * read off the z axis, where cos(lat) vanishes. */
export function ecefToGeodetic([x, y, z]) {
  const r = Math.hypot(x, y);
  const lon = Math.atan2(y, x);
  let lat = Math.atan2(z, r * (1 - E2));
  let h = 0;
  for (let k = 0; k < 20; k++) {
    const [sl, cl] = [Math.sin(lat), Math.cos(lat)];
    const n = A / Math.sqrt(1 - E2 * sl * sl);
    h = Math.abs(cl) > 0.5 ? r / cl - n : z / sl - n * (1 - E2);
    const next = Math.atan2(z, r * (1 - (E2 * n) / (n + h)));
    const done = Math.abs(next - lat) < 1e-15;
    lat = next;
    if (done) break;
  }
  return [lat / RAD, lon / RAD, h];
}

/** The tangent frame at an origin { lat, lon, alt? } (degrees, m): ECEF to NED and back. */
export class Tangent {
  constructor(origin) {
    this.origin = { lat: origin.lat, lon: origin.lon, alt: origin.alt ?? 0 };
    const [sl, cl] = [Math.sin(origin.lat * RAD), Math.cos(origin.lat * RAD)];
    const [so, co] = [Math.sin(origin.lon * RAD), Math.cos(origin.lon * RAD)];
    // Rows: the north, east and down unit vectors at the origin, in ECEF.
    this.axes = [[-sl * co, -sl * so, cl], [-so, co, 0], [-cl * co, -cl * so, -sl]];
    this.centre = geodeticToEcef(this.origin.lat, this.origin.lon, this.origin.alt);
  }

  /** [north, east, down] (m) of a geodetic point (degrees, m). */
  ned(lat, lon, h) {
    const p = geodeticToEcef(lat, lon, h);
    const d = [p[0] - this.centre[0], p[1] - this.centre[1], p[2] - this.centre[2]];
    return this.axes.map((u) => u[0] * d[0] + u[1] * d[1] + u[2] * d[2]);
  }

  /** [latitude, longitude] (degrees) and height (m) of a point given in NED. */
  geodetic(ned) {
    const p = [...this.centre];
    this.axes.forEach((u, k) => { for (let i = 0; i < 3; i++) p[i] += ned[k] * u[i]; });
    return ecefToGeodetic(p);
  }

  /** The local [x, y] (m, north and east) of a latitude and longitude at the origin's height. */
  local(lat, lon) {
    const [n, e] = this.ned(lat, lon, this.origin.alt);
    return [n, e];
  }

  /** [latitude, longitude] (degrees) at the origin's height whose local position is p: the inverse
   * of local(). The point straight below p in the plane is found by stepping the down coordinate by
   * the height still wrong; four passes meet the micrometre within 100 km. */
  latLon(p) {
    let down = (0.5 * (p[0] * p[0] + p[1] * p[1])) / A;
    let lat = this.origin.lat;
    let lon = this.origin.lon;
    for (let k = 0; k < 8; k++) {
      const [la, lo, h] = this.geodetic([p[0], p[1], down]);
      [lat, lon] = [la, lo];
      const off = h - this.origin.alt;
      if (Math.abs(off) < 1e-6) break;
      down += off;
    }
    return [lat, lon];
  }
}

// The map's origin is copied with every edit of the map (store.js), so a frame is kept per value.
let last = null;

/** The tangent frame at `origin`, made once per origin value (a pointer move asks at every event). */
export function tangentAt(origin) {
  const key = `${origin.lat},${origin.lon},${origin.alt ?? 0}`;
  if (!last || last.key !== key) last = { key, t: new Tangent(origin) };
  return last.t;
}

/** What is wrong with an origin { lat, lon, alt? }, in words, or null. */
export function originProblem(o) {
  if (!o || typeof o !== 'object' || Array.isArray(o)) return 'an origin is {"lat": deg, "lon": deg} with an optional "alt" (m)';
  if (typeof o.lat !== 'number' || !(o.lat >= -90 && o.lat <= 90)) return `a latitude is -90 to 90 degrees, got ${o.lat}`;
  if (typeof o.lon !== 'number' || !(o.lon >= -180 && o.lon <= 180)) return `a longitude is -180 to 180 degrees, got ${o.lon}`;
  if (o.alt !== undefined && !(typeof o.alt === 'number' && Number.isFinite(o.alt))) return `the origin's alt is a height in m, got ${o.alt}`;
  return null;
}

/** "47.397742° N, 8.545594° E": six decimals, a tenth of a metre. */
export function formatLatLon(lat, lon, d = 6) {
  return `${Math.abs(lat).toFixed(d)}° ${lat < 0 ? 'S' : 'N'}, ${Math.abs(lon).toFixed(d)}° ${lon < 0 ? 'W' : 'E'}`;
}
