//! Exact Euclidean distance transform of a regular grid (Felzenszwalb and Huttenlocher, "Distance
//! Transforms of Sampled Functions", 2012): for every node, the distance to the nearest seed node, in
//! two passes of a 1-D lower envelope of parabolas. Linear in the node count, whatever the seeds.
//!
//! Layout as the clearance field's: node (i, j) at `i * ny + j` (i along x, j along y), distances in
//! node units.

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
    let (mut f, mut d) = (vec![0.0; n], vec![0.0; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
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

/// d(q) = min over p of (q - p)^2 + f(p): the lower envelope of the parabolas rooted at each p.
fn envelope(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    // Where the parabola of q overtakes that of p.
    let cross =
        |q: usize, p: usize| ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
    let mut k = 0;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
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
    for (q, out) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *out = (q as f64 - p as f64).powi(2) + f[p];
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
}
