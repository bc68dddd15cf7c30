//! Exact Euclidean distance transform of a regular grid (Felzenszwalb and Huttenlocher, "Distance
//! Transforms of Sampled Functions", 2012): for every node, the distance to the nearest seed node, in
//! two passes of a 1-D lower envelope of parabolas. Linear in the node count, whatever the seeds.
//!
//! Layout as the clearance field's: node (i, j) at `i * ny + j` (i along x, j along y), distances in
//! node units. [`sampled_transform`] gives the same distances at a sub-lattice of query points only,
//! for a field coarser than the lattice its seeds lie on.

/// Stands for "no seed": large enough to lose every comparison, small enough that squaring
/// differences of it stays finite in f64.
const FAR: f64 = 1.0e20;

/// Distance (node units) from each node of an `nx` x `ny` grid to the nearest node where `seed` is
/// true; `f32::INFINITY` everywhere when there is none.
pub fn distance_transform(seed: &[bool], nx: usize, ny: usize) -> Vec<f32> {
    assert_eq!(seed.len(), nx * ny, "one flag per node");
    if !seed.iter().any(|&s| s) {
        return vec![f32::INFINITY; nx * ny];
    }
    let mut sq: Vec<f64> = seed.iter().map(|&s| if s { 0.0 } else { FAR }).collect();
    let n = nx.max(ny);
    let at: Vec<f64> = (0..n).map(|q| q as f64).collect();
    let (mut f, mut d) = (vec![0.0; n], vec![0.0; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
    let envelope = |f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]| {
        let p = &at[..f.len()];
        lower_envelope(p, f, v, z, p.iter().copied(), |q, s| d[q] = s);
    };
    // Along j (contiguous) within each i, then along i.
    for i in 0..nx {
        let row = &mut sq[i * ny..(i + 1) * ny];
        f[..ny].copy_from_slice(row);
        envelope(&f[..ny], &mut d[..ny], &mut v, &mut z);
        row.copy_from_slice(&d[..ny]);
    }
    for j in 0..ny {
        for i in 0..nx {
            f[i] = sq[i * ny + j];
        }
        envelope(&f[..nx], &mut d[..nx], &mut v, &mut z);
        for i in 0..nx {
            sq[i * ny + j] = d[i];
        }
    }
    sq.into_iter().map(|s| if s >= FAR { f32::INFINITY } else { s.sqrt() as f32 }).collect()
}

/// Distance (lattice units) from each query point (qa[i], qb[j]) to the nearest seed of an
/// `na` x `nb` lattice (points (a, b) for a < na, b < nb; no seed beyond it), computed only where it
/// is asked: the first pass runs along a on every lattice row, the second along b only at the
/// queried columns, so the cost is about na nb + qa.len() nb whatever the seeds, and a field far
/// coarser than the lattice costs little more than reading it. `seeds(b, row)` fills row b's flags
/// (`row[a]`). Queries are sorted ascending and may lie off the lattice. Out: `i * qb.len() + j`;
/// infinity where there is no seed.
pub fn sampled_transform(
    (na, nb): (usize, usize),
    mut seeds: impl FnMut(usize, &mut [bool]),
    qa: &[i64],
    qb: &[i64],
) -> Vec<f32> {
    const NONE: u32 = u32::MAX;
    let nq = qa.len();
    // Squared distance along a from each queried column to the row's nearest seed, out of a sweep
    // each way along the row, for the rows that have a seed (`live`, the only ones the second pass
    // reads): `along[k * nq + i]` for the k-th of them.
    let mut along: Vec<u32> = Vec::new();
    let (mut row, mut left, mut right) = (vec![false; na], vec![NONE; na], vec![NONE; na]);
    let mut live = Vec::with_capacity(nb);
    for b in 0..nb {
        seeds(b, &mut row);
        let (Some(first), Some(last)) = (row.iter().position(|&s| s), row.iter().rposition(|&s| s)) else {
            continue;
        };
        live.push(b);
        along.resize(live.len() * nq, NONE);
        let out = &mut along[(live.len() - 1) * nq..];
        if first == 0 && last == na - 1 && row.iter().all(|&s| s) {
            out.fill(0);
            continue;
        }
        let mut d = NONE;
        for (l, &s) in left.iter_mut().zip(&row) {
            d = if s { 0 } else { d.saturating_add(1) };
            *l = d;
        }
        d = NONE;
        for (r, &s) in right.iter_mut().zip(&row).rev() {
            d = if s { 0 } else { d.saturating_add(1) };
            *r = d;
        }
        for (out, &q) in out.iter_mut().zip(qa) {
            let d = if q < first as i64 {
                first as i64 - q
            } else if q > last as i64 {
                q - last as i64
            } else {
                left[q as usize].min(right[q as usize]) as i64
            };
            *out = (d * d) as u32;
        }
    }
    // Along b at each queried column, over the live rows (a live row has a value at every column),
    // a block of columns at a time so that the rows are read in runs rather than one cache line
    // per value.
    const BLOCK: usize = 16;
    let p: Vec<f64> = live.iter().map(|&b| b as f64).collect();
    let (mut v, mut z) = (vec![0usize; p.len()], vec![0.0; p.len() + 1]);
    let mut f: Vec<Vec<f64>> = (0..BLOCK).map(|_| vec![0.0; p.len()]).collect();
    let mut out = vec![f32::INFINITY; nq * qb.len()];
    if p.is_empty() {
        return out;
    }
    for i0 in (0..nq).step_by(BLOCK) {
        let width = BLOCK.min(nq - i0);
        for (k, run) in along.chunks_exact(nq).enumerate() {
            for (c, &g) in run[i0..i0 + width].iter().enumerate() {
                f[c][k] = g as f64;
            }
        }
        for (c, f) in f.iter().enumerate().take(width) {
            let i = i0 + c;
            let row = &mut out[i * qb.len()..(i + 1) * qb.len()];
            lower_envelope(&p, f, &mut v, &mut z, qb.iter().map(|&q| q as f64), |j, s| row[j] = s.sqrt() as f32);
        }
    }
    out
}

/// min over s of (q - p[s])^2 + f[s], the lower envelope of the parabolas rooted at p (ascending),
/// at each of the ascending `queries`, given to `put(query's index, value)`. `v` and `z` are
/// scratch of p's length (and one more): the envelope's k-th parabola is `v[k]`, lowest on
/// [z[k], z[k + 1]].
fn lower_envelope(
    p: &[f64],
    f: &[f64],
    v: &mut [usize],
    z: &mut [f64],
    queries: impl Iterator<Item = f64>,
    mut put: impl FnMut(usize, f64),
) {
    let cross = |q: usize, s: usize| ((f[q] + p[q] * p[q]) - (f[s] + p[s] * p[s])) / (2.0 * (p[q] - p[s]));
    let mut k = 0;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..p.len() {
        let mut s = cross(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = cross(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (j, q) in queries.enumerate() {
        while z[k + 1] < q {
            k += 1;
        }
        let s = v[k];
        put(j, (q - p[s]).powi(2) + f[s]);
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
        let d = sampled_transform((na, nb), |b, row| (0..na).for_each(|a| row[a] = seed(a, b)), &qa, &qb);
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
        let none = sampled_transform((3, 3), |_, row| row.fill(false), &[0, 1], &[2]);
        assert!(none.iter().all(|d| d.is_infinite()));
    }
}
