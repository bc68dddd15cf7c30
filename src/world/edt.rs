//! Exact Euclidean distance transform of a regular grid (Felzenszwalb and Huttenlocher, "Distance
//! Transforms of Sampled Functions", 2012): for every node, the distance to the nearest seed node, in
//! two passes of a 1-D lower envelope of parabolas. Linear in the node count, whatever the seeds.
//!
//! Layout as the clearance field's: node (i, j) at `i * ny + j` (i along x, j along y), distances in
//! node units. [`sampled_transform`] gives the same distances at a sub-lattice of query points only,
//! for a field coarser than the lattice its seeds lie on.

/// Stands for "no seed", in squared node units: larger than any squared distance on a grid the wire
/// accepts, and small enough that sums and the envelope's cross products stay exact in i64 and i128.
const FAR: i64 = 1 << 60;

/// Distance (node units) from each node of an `nx` x `ny` grid to the nearest node where `seed` is
/// true; `f32::INFINITY` everywhere when there is none.
pub fn distance_transform(seed: &[bool], nx: usize, ny: usize) -> Vec<f32> {
    assert_eq!(seed.len(), nx * ny, "one flag per node");
    if !seed.iter().any(|&s| s) {
        return vec![f32::INFINITY; nx * ny];
    }
    let mut sq: Vec<i64> = seed.iter().map(|&s| if s { 0 } else { FAR }).collect();
    let at: Vec<i64> = (0..nx.max(ny) as i64).collect();
    let mut f = vec![0; nx.max(ny)];
    let mut scratch = Envelope::new(nx.max(ny));
    // Along j (contiguous) within each i, for the lines that hold a seed (`live`): the others stay
    // "no seed", and in the second pass every value of a live line is finite and below any of
    // theirs, so their parabolas are left out there (a sparse map's many empty lines cost nothing).
    let mut live = Vec::with_capacity(nx);
    for i in 0..nx {
        if !seed[i * ny..(i + 1) * ny].contains(&true) {
            continue;
        }
        live.push(i as i64);
        let row = &mut sq[i * ny..(i + 1) * ny];
        f[..ny].copy_from_slice(row);
        scratch.lower(&at[..ny], &f[..ny], at[..ny].iter().copied(), |q, s| row[q] = s);
    }
    // Then along i, over the live lines.
    for j in 0..ny {
        for (f, &i) in f.iter_mut().zip(&live) {
            *f = sq[i as usize * ny + j];
        }
        scratch.lower(&live, &f[..live.len()], at[..nx].iter().copied(), |q, s| sq[q * ny + j] = s);
    }
    sq.into_iter().map(to_distance).collect()
}

/// A squared distance in node units as a distance; infinity for "no seed".
fn to_distance(sq: i64) -> f32 {
    if sq >= FAR { f32::INFINITY } else { (sq as f64).sqrt() as f32 }
}

/// Distance (lattice units) from each query point (qa[i], qb[j]) to the nearest seed of an
/// `na` x `nb` lattice (points (a, b) for a < na, b < nb; no seed beyond it), computed only where it
/// is asked: the first pass runs along a on every lattice row, the second along b only at the
/// queried columns, so the cost is about na nb / 64 + (qa.len() + 1) nb whatever the seeds, and a
/// field far coarser than the lattice costs little more than reading it. `seeds(b, row)` fills row
/// b's flags as words (point a is bit `a % 64` of `row[a / 64]`; the row comes cleared, bits from na
/// on must stay clear). Queries are sorted ascending and may lie off the lattice. Out:
/// `i * qb.len() + j`; infinity where there is no seed.
pub fn sampled_transform(
    (na, nb): (usize, usize),
    mut seeds: impl FnMut(usize, &mut [u64]),
    qa: &[i64],
    qb: &[i64],
) -> Vec<f32> {
    let nq = qa.len();
    // Distance along a from each queried column to the row's nearest seed, for the rows that have
    // a seed (`live`, the only ones the second pass reads): `along[k * nq + i]` for the k-th of them.
    let mut along: Vec<u32> = Vec::new();
    let mut row = vec![0u64; na.div_ceil(64)];
    let mut live = Vec::with_capacity(nb);
    for b in 0..nb {
        row.fill(0);
        seeds(b, &mut row);
        let (Some(first), Some(last)) = (next_set(&row, 0), prev_set(&row, na as i64 - 1)) else {
            continue;
        };
        live.push(b as i64);
        along.resize(live.len() * nq, 0);
        let out = &mut along[(live.len() - 1) * nq..];
        // The nearest seed at or below each query and at or above it, found by a merge: queries
        // ascend, and `next` (the first seed at or above the last query) is searched for again
        // only once a query passes it, so each run of words is read about once.
        let (mut prev, mut next) = (first, i64::MIN);
        for (out, &q) in out.iter_mut().zip(qa) {
            let d = if q <= first {
                first - q
            } else if q >= last {
                q - last
            } else {
                if next < q {
                    prev = prev_set(&row, q).expect("a seed at or below a query past the first");
                    next = next_set(&row, q).expect("a seed at or above a query before the last");
                } else if next == q {
                    prev = q;
                }
                (q - prev).min(next - q)
            };
            *out = d as u32;
        }
    }
    // Along b at each queried column, over the live rows (a live row has a value at every column),
    // a block of columns at a time so that the rows are read in runs rather than one cache line
    // per value.
    const BLOCK: usize = 16;
    let mut out = vec![f32::INFINITY; nq * qb.len()];
    if live.is_empty() {
        return out;
    }
    let mut scratch = Envelope::new(live.len());
    let mut f: Vec<Vec<i64>> = (0..BLOCK).map(|_| vec![0; live.len()]).collect();
    for i0 in (0..nq).step_by(BLOCK) {
        let width = BLOCK.min(nq - i0);
        for (k, run) in along.chunks_exact(nq).enumerate() {
            for (c, &g) in run[i0..i0 + width].iter().enumerate() {
                f[c][k] = g as i64 * g as i64;
            }
        }
        for (c, f) in f.iter().enumerate().take(width) {
            let i = i0 + c;
            let row = &mut out[i * qb.len()..(i + 1) * qb.len()];
            scratch.lower(&live, f, qb.iter().copied(), |j, s| row[j] = to_distance(s));
        }
    }
    out
}

/// The index of the first set bit of `row` (bit `a % 64` of word `a / 64`) at or above `from`.
pub(crate) fn next_set(row: &[u64], from: i64) -> Option<i64> {
    let from = from.max(0) as usize;
    let mut k = from / 64;
    let mut word = *row.get(k)? & (!0u64 << (from % 64));
    loop {
        if word != 0 {
            return Some((k * 64) as i64 + word.trailing_zeros() as i64);
        }
        k += 1;
        word = *row.get(k)?;
    }
}

/// The index of the last set bit of `row` at or below `upto`.
pub(crate) fn prev_set(row: &[u64], upto: i64) -> Option<i64> {
    if upto < 0 || row.is_empty() {
        return None;
    }
    let upto = (upto as usize).min(row.len() * 64 - 1);
    let mut k = upto / 64;
    let mut word = row[k] & (!0u64 >> (63 - upto % 64));
    loop {
        if word != 0 {
            return Some((k * 64 + 63) as i64 - word.leading_zeros() as i64);
        }
        k = k.checked_sub(1)?;
        word = row[k];
    }
}

/// Scratch for [`Envelope::lower`], reused across the lines of a transform.
struct Envelope {
    /// The envelope's k-th parabola is `v[k]`, lowest from `z[k]` to `z[k + 1]`; a breakpoint is
    /// the fraction `zn / zd` (zd > 0), so that it is compared exactly, with no division.
    v: Vec<usize>,
    zn: Vec<i64>,
    zd: Vec<i64>,
}

impl Envelope {
    fn new(n: usize) -> Self {
        Envelope { v: vec![0; n], zn: vec![0; n], zd: vec![1; n] }
    }

    /// min over s of (q - p[s])^2 + f[s], the lower envelope of the parabolas rooted at p
    /// (ascending, distinct) with offsets f, at each of the ascending `queries`, given to
    /// `put(query's index, value)`. Integers throughout, so the minimum is exact.
    fn lower(&mut self, p: &[i64], f: &[i64], queries: impl Iterator<Item = i64>, mut put: impl FnMut(usize, i64)) {
        let (v, zn, zd) = (&mut self.v, &mut self.zn, &mut self.zd);
        // Where parabola q comes below parabola s (p[s] < p[q]), as a fraction.
        let cross = |q: usize, s: usize| ((f[q] + p[q] * p[q]) - (f[s] + p[s] * p[s]), 2 * (p[q] - p[s]));
        // Is n / d at or before breakpoint k (k >= 1; breakpoint 0 is minus infinity)?
        let at_or_before = |(n, d): (i64, i64), zn: &[i64], zd: &[i64], k: usize| {
            k > 0 && n as i128 * zd[k] as i128 <= zn[k] as i128 * d as i128
        };
        let mut k = 0;
        v[0] = 0;
        for q in 1..p.len() {
            let mut s = cross(q, v[k]);
            while at_or_before(s, zn, zd, k) {
                k -= 1;
                s = cross(q, v[k]);
            }
            k += 1;
            v[k] = q;
            (zn[k], zd[k]) = s;
        }
        let last = k;
        k = 0;
        for (j, q) in queries.enumerate() {
            // Past breakpoint k + 1 when it lies below q.
            while k < last && (zn[k + 1] as i128) < q as i128 * zd[k + 1] as i128 {
                k += 1;
            }
            let s = v[k];
            put(j, (q - p[s]) * (q - p[s]) + f[s]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_brute_force_on_scattered_seeds() {
        let (nx, ny) = (37, 23);
        let seed: Vec<bool> = (0..nx * ny).map(|k| (k * 7919) % 97 < 3).collect();
        let seeds: Vec<(usize, usize)> = (0..nx * ny).filter(|&k| seed[k]).map(|k| (k / ny, k % ny)).collect();
        let d = distance_transform(&seed, nx, ny);
        for i in 0..nx {
            for j in 0..ny {
                let brute = seeds
                    .iter()
                    .map(|&(a, b)| ((i as f64 - a as f64).powi(2) + (j as f64 - b as f64).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min);
                assert!((d[i * ny + j] as f64 - brute).abs() < 1e-4, "({i}, {j}): {} vs {brute}", d[i * ny + j]);
            }
        }
    }

    #[test]
    fn no_seed_is_infinitely_far_and_one_row_works() {
        assert!(distance_transform(&[false; 6], 2, 3).iter().all(|d| d.is_infinite()));
        let d = distance_transform(&[false, false, true, false], 1, 4);
        assert_eq!(d, vec![2.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn sampled_equals_brute_force_off_and_on_the_lattice() {
        let (na, nb) = (31, 19);
        let seed = |a: usize, b: usize| (a * 7 + b * 13) % 41 < 2;
        let qa: Vec<i64> = (-4..40).step_by(3).collect();
        let qb: Vec<i64> = (-5..25).step_by(2).collect();
        let d = sampled_transform(
            (na, nb),
            |b, row| (0..na).filter(|&a| seed(a, b)).for_each(|a| row[a / 64] |= 1 << (a % 64)),
            &qa,
            &qb,
        );
        for (i, &a) in qa.iter().enumerate() {
            for (j, &b) in qb.iter().enumerate() {
                let mut brute = f64::INFINITY;
                for s in 0..na {
                    for t in (0..nb).filter(|&t| seed(s, t)) {
                        brute = brute.min(((a - s as i64).pow(2) as f64 + (b - t as i64).pow(2) as f64).sqrt());
                    }
                }
                let got = d[i * qb.len() + j] as f64;
                assert!((got - brute).abs() < 1e-4, "({a}, {b}): {got} vs {brute}");
            }
        }
        let none = sampled_transform((3, 3), |_, _| {}, &[0, 1], &[2]);
        assert!(none.iter().all(|d| d.is_infinite()));
    }
}
