//! An occupancy grid as an obstacle: the union of its occupied cells, each an exact square.
//!
//! Layout as nav_msgs/OccupancyGrid's, in our frame: cell (i, j) covers x in [x0 + i r, x0 + (i+1) r]
//! and y in [y0 + j r, y0 + (j+1) r] (i along x, north; j along y, east); its value is
//! `data[j * width + i]`. Distances are exact: a ring search over cells outward from the query,
//! stopped once no farther ring can hold anything nearer.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::Bounds;
use super::edt::{next_set, prev_set};

/// A grid's cell values, int8 as nav_msgs has them: 0-100 occupancy, -1 unknown. On the wire the
/// base64 of the bytes (two's complement, so -1 is 0xFF) or a JSON array of ints; written as base64.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GridData(pub Vec<i8>);

impl Serialize for GridData {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&base64_encode(&self.0))
    }
}

impl<'de> Deserialize<'de> for GridData {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = GridData;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("the base64 of width * height int8 cells, or an array of ints from -128 to 127")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<GridData, E> {
                base64_decode(s).map(GridData).map_err(E::custom)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<GridData, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 22));
                while let Some(v) = seq.next_element::<i8>()? {
                    out.push(v);
                }
                Ok(GridData(out))
            }
        }
        d.deserialize_any(V)
    }
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn base64_encode(bytes: &[i8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0] as u8, chunk.get(1).map_or(0, |&x| x as u8), chunk.get(2).map_or(0, |&x| x as u8)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            out.push(if k <= chunk.len() { ALPHABET[(n >> (18 - 6 * k)) as usize & 63] as char } else { '=' });
        }
    }
    out
}

/// Standard base64 (RFC 4648), padding optional, no whitespace.
fn base64_decode(s: &str) -> Result<Vec<i8>, String> {
    let s = s.trim_end_matches('=').as_bytes();
    if s.len() % 4 == 1 {
        return Err(format!("not base64: {} characters cannot encode whole bytes", s.len()));
    }
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for (at, &c) in s.iter().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return Err(format!("not base64: character {at} is {:?}", c as char)),
        };
        acc = acc << 6 | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8 as i8);
        }
    }
    Ok(out)
}

/// Whether an unknown cell (-1) is free space or an obstacle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unknown {
    #[default]
    Free,
    Obstacle,
}

/// map_server's default occupied threshold, 0.65, in the grid's 0-100 scale.
pub fn default_occupied_threshold() -> i8 {
    65
}

/// The occupied cells of a grid, ready for distance queries.
#[derive(Clone, Debug)]
pub struct Cells {
    pub origin: [f64; 2],
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
    /// Cell (i, j)'s occupancy: bit `i % 64` of word `j * words + i / 64`, each row starting on a
    /// word of its own, so that a row is read 64 cells at a time (and a costmap of 4 million cells
    /// holds half a megabyte).
    occupied: Vec<u64>,
    /// Words per row.
    words: usize,
    /// Cell index box (i0, j0, i1, j1), inclusive, around the occupied cells; None if none is.
    occupied_box: Option<(usize, usize, usize, usize)>,
}

impl Cells {
    /// The cells at or above `threshold`, and the unknown ones if `unknown` says they are obstacles.
    /// `data` must hold `width * height` values (checked at the edge).
    pub fn new(
        origin: [f64; 2],
        resolution: f64,
        width: usize,
        height: usize,
        data: &[i8],
        threshold: i8,
        unknown: Unknown,
    ) -> Self {
        let words = width.div_ceil(64);
        let mut occupied = vec![0u64; words * height];
        let mut b: Option<(usize, usize, usize, usize)> = None;
        // A grid of no width has no rows to read (and chunks of zero would panic).
        for (j, (row, out)) in data.chunks_exact(width.max(1)).zip(occupied.chunks_exact_mut(words.max(1))).enumerate()
        {
            for (cells, word) in row.chunks(64).zip(out.iter_mut()) {
                *word = cells.iter().enumerate().fold(0u64, |w, (k, &v)| {
                    let on = if v < 0 { unknown == Unknown::Obstacle } else { v >= threshold };
                    w | (on as u64) << k
                });
            }
            let (Some(first), Some(last)) = (next_set(out, 0), prev_set(out, width as i64 - 1)) else {
                continue;
            };
            let (first, last) = (first as usize, last as usize);
            b = Some(match b {
                None => (first, j, last, j),
                Some((i0, j0, i1, _)) => (i0.min(first), j0, i1.max(last), j),
            });
        }
        Cells { origin, resolution, width, height, occupied, words, occupied_box: b }
    }

    pub fn is_occupied(&self, i: usize, j: usize) -> bool {
        self.occupied[j * self.words + i / 64] >> (i % 64) & 1 == 1
    }

    /// Row j's occupancy as words: cell (i, j) is bit `i % 64` of word `i / 64`; bits past the
    /// width are clear.
    pub fn row_words(&self, j: usize) -> &[u64] {
        &self.occupied[j * self.words..(j + 1) * self.words]
    }

    /// Box around the occupied cells, m, or None if there is none.
    pub fn aabb(&self) -> Option<Bounds> {
        let (i0, j0, i1, j1) = self.occupied_box?;
        Some(Bounds { min: self.corner(i0, j0), max: self.corner(i1 + 1, j1 + 1) })
    }

    /// The whole grid's box, m, occupied or not.
    pub fn extent(&self) -> Bounds {
        Bounds { min: self.origin, max: self.corner(self.width, self.height) }
    }

    pub fn corner(&self, i: usize, j: usize) -> [f64; 2] {
        [self.origin[0] + i as f64 * self.resolution, self.origin[1] + j as f64 * self.resolution]
    }

    /// Every occupied cell's (i, j), row by row.
    pub fn occupied(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.occupied
            .chunks_exact(self.words.max(1))
            .enumerate()
            .flat_map(|(j, row)| set_bits(row, 0, self.width).map(move |i| (i, j)))
    }

    /// Calls `f(i, j)` for each occupied cell that overlaps box `b`, row by row.
    pub fn each_occupied_within(&self, b: &Bounds, mut f: impl FnMut(usize, usize)) {
        let Some((i0, j0, i1, j1)) = self.occupied_box else { return };
        let r = self.resolution;
        let lo = |v: f64, o: f64, first: usize| ((v - o) / r).floor().max(first as f64) as usize;
        let hi = |v: f64, o: f64, last: usize| ((v - o) / r).floor().min(last as f64);
        let (ia, ja) = (lo(b.min[0], self.origin[0], i0), lo(b.min[1], self.origin[1], j0));
        let (ib, jb) = (hi(b.max[0], self.origin[0], i1), hi(b.max[1], self.origin[1], j1));
        if ib < ia as f64 || jb < ja as f64 {
            return;
        }
        for j in ja..=jb as usize {
            for i in set_bits(self.row_words(j), ia, ib as usize + 1) {
                f(i, j);
            }
        }
    }

    /// Distance from `(x, y)` to the square of cell (i, j), 0 inside it.
    fn to_cell(&self, x: f64, y: f64, i: usize, j: usize) -> f64 {
        let [cx, cy] = self.corner(i, j);
        let dx = (cx - x).max(x - cx - self.resolution).max(0.0);
        let dy = (cy - y).max(y - cy - self.resolution).max(0.0);
        dx.hypot(dy)
    }

    /// Signed distance (m) to the union of occupied cells: positive outside, minus the depth (the
    /// distance to the nearest free cell or to the grid's edge, beyond which all is free) inside.
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        let Some(occupied_box) = self.occupied_box else { return f64::INFINITY };
        let r = self.resolution;
        let (gx, gy) = ((x - self.origin[0]) / r, (y - self.origin[1]) / r);
        let within = gx >= 0.0 && gy >= 0.0 && gx < self.width as f64 && gy < self.height as f64;
        if within && self.is_occupied(gx as usize, gy as usize) {
            let e = self.extent();
            let edge = (x - e.min[0]).min(e.max[0] - x).min(y - e.min[1]).min(e.max[1] - y);
            let (i0, j0, i1, j1) = (0, 0, self.width - 1, self.height - 1);
            return -self.nearest(x, y, false, (i0, j0, i1, j1), edge);
        }
        self.nearest(x, y, true, occupied_box, f64::INFINITY)
    }

    /// Distance to the nearest cell whose occupancy is `occupied` within the index box `within`
    /// (no nearer than `best`, which is returned if nothing nearer is found). Rings of cells around
    /// the query's cell: every cell of ring k is at least (k - 1) r away, so the search stops there.
    fn nearest(
        &self,
        x: f64,
        y: f64,
        occupied: bool,
        (i0, j0, i1, j1): (usize, usize, usize, usize),
        mut best: f64,
    ) -> f64 {
        let r = self.resolution;
        let clamp = |g: f64, hi: usize| (g.floor().max(0.0) as usize).min(hi);
        let ci = clamp((x - self.origin[0]) / r, self.width - 1) as i64;
        let cj = clamp((y - self.origin[1]) / r, self.height - 1) as i64;
        // Rings that cannot reach the box are skipped whole.
        let gap = |c: i64, lo: usize, hi: usize| (lo as i64 - c).max(c - hi as i64).max(0);
        let first = gap(ci, i0, i1).max(gap(cj, j0, j1));
        let last =
            (ci - i0 as i64).abs().max((ci - i1 as i64).abs()).max((cj - j0 as i64).abs()).max((cj - j1 as i64).abs());
        let inside = |i: i64, j: i64| i >= i0 as i64 && i <= i1 as i64 && j >= j0 as i64 && j <= j1 as i64;
        for k in first..=last {
            if (k - 1) as f64 * r >= best {
                break;
            }
            for (i, j) in super::ring((ci, cj), k) {
                if inside(i, j) && self.is_occupied(i as usize, j as usize) == occupied {
                    best = best.min(self.to_cell(x, y, i as usize, j as usize));
                }
            }
        }
        best
    }
}

/// The set bits of `row` (bit `i % 64` of word `i / 64` for index i) in `from..to`, ascending.
pub(crate) fn set_bits(row: &[u64], from: usize, to: usize) -> impl Iterator<Item = usize> + '_ {
    let mut k = from / 64;
    let mut word = row.get(k).map_or(0, |w| w & (!0u64 << (from % 64)));
    std::iter::from_fn(move || {
        loop {
            if word != 0 {
                let i = k * 64 + word.trailing_zeros() as usize;
                word &= word - 1;
                return (i < to).then_some(i);
            }
            k += 1;
            if k * 64 >= to || k >= row.len() {
                return None;
            }
            word = row[k];
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(c: &Cells, x: f64, y: f64) -> f64 {
        let mut best = f64::INFINITY;
        for (i, j) in c.occupied() {
            best = best.min(c.to_cell(x, y, i, j));
        }
        if best > 0.0 {
            return best;
        }
        // Inside: the nearest free cell or the grid's edge.
        let e = c.extent();
        let mut depth = (x - e.min[0]).min(e.max[0] - x).min(y - e.min[1]).min(e.max[1] - y);
        for j in 0..c.height {
            for i in 0..c.width {
                if !c.is_occupied(i, j) {
                    depth = depth.min(c.to_cell(x, y, i, j));
                }
            }
        }
        -depth
    }

    #[test]
    fn ring_search_equals_brute_force_inside_outside_and_far_away() {
        let (w, h) = (23, 17);
        let data: Vec<i8> = (0..w * h)
            .map(|k| {
                if (k * 31) % 11 < 3 || (40..60).contains(&k) {
                    100
                } else if k % 13 == 0 {
                    -1
                } else {
                    0
                }
            })
            .collect();
        for unknown in [Unknown::Free, Unknown::Obstacle] {
            let c = Cells::new([-3.0, 2.0], 0.25, w, h, &data, 65, unknown);
            for k in 0..3000 {
                let x = -6.0 + 12.0 * ((k as f64 * 0.618_033_988_75) % 1.0);
                let y = -1.0 + 11.0 * ((k as f64 * 0.414_213_562_37) % 1.0);
                let (a, b) = (c.signed_distance(x, y), brute(&c, x, y));
                assert!((a - b).abs() < 1e-12, "({x}, {y}): {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_grid_of_no_width_or_height_is_empty() {
        for (w, h) in [(0, 3), (3, 0), (0, 0)] {
            let c = Cells::new([0.0, 0.0], 0.5, w, h, &[], 65, Unknown::Obstacle);
            assert!(c.aabb().is_none() && c.occupied().next().is_none(), "{w} x {h}");
            assert!(c.signed_distance(0.2, 0.2).is_infinite());
        }
    }

    #[test]
    fn base64_round_trips_and_names_what_is_wrong() {
        let bytes: Vec<i8> = vec![0, -1, 100, 65, 7];
        assert_eq!(base64_encode(&bytes), "AP9kQQc=");
        assert_eq!(base64_decode("AP9kQQc=").unwrap(), bytes);
        assert_eq!(base64_decode("AP9kQQc").unwrap(), bytes);
        assert!(base64_decode("AP9k*Qc=").unwrap_err().contains("character 4"));
        assert!(base64_decode("A").is_err());
    }

    #[test]
    fn the_wire_layout_is_nav_msgs() {
        // 3 wide, 2 high: only data[1 * 3 + 2] (i = 2, j = 1) is occupied.
        let c = Cells::new([10.0, 20.0], 0.5, 3, 2, &[0, 0, 0, 0, 0, 100], 65, Unknown::Free);
        let b = c.aabb().unwrap();
        assert_eq!((b.min, b.max), ([11.0, 20.5], [11.5, 21.0]));
        assert!(c.signed_distance(11.25, 20.75) < 0.0);
        assert!((c.signed_distance(10.0, 20.75) - 1.0).abs() < 1e-12);
    }
}
