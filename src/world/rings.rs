//! A polygon's share of the clearance field, from its edges rather than node by node: the exact
//! signed distance at every node within `reach` of an edge, and a bound deeper inside. The work
//! follows the outline's length, not its box times its vertex count, so a geofence of hundreds of
//! vertices around a square kilometre costs what its perimeter costs.
//!
//! Frames and units as the field's: world metres, node (i, j) at `min + (i h, j h)`, values at
//! `i * ny + j`.

use super::field::Grid;
use super::outline::point_segment_squared;

/// Every edge of `rings` (each closed, last vertex to first).
fn edges<'a>(rings: &'a [&'a [[f64; 2]]]) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + 'a {
    rings.iter().flat_map(|r| super::outline::edges(r))
}

/// Lowers the nodes of `grid` (values `values`) to the signed distance to the polygon whose outer
/// ring and holes are `rings`: exact within `reach` of an edge; beyond, outside, the distance to
/// some edge or none (past `reach` either way: the field's cap, below it, decides); and inside,
/// minus the distance to some edge or minus half the polygon box's shorter side (no point inside
/// is deeper), a lower bound either way.
/// Inside is by the even-odd rule along each column of nodes, which for a valid polygon with holes
/// is the polygon's inside.
pub fn lower(values: &mut [f32], grid: Grid, rings: &[&[[f64; 2]]], reach: f64) {
    let Grid { min, h, nx, ny } = grid;
    let (lo, hi) = edges(rings).fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), (a, _)| {
        ([lo[0].min(a[0]), lo[1].min(a[1])], [hi[0].max(a[0]), hi[1].max(a[1])])
    });
    if lo[0] > hi[0] {
        return;
    }
    // The window of nodes within `reach` of the box.
    let span = |a: f64, b: f64, o: f64, n: usize| {
        let first = ((a - o) / h).ceil().max(0.0) as usize;
        let last = ((b - o) / h).floor();
        (last >= 0.0 && first < n).then(|| (first, (last as usize).min(n - 1)))
    };
    let (Some((i0, i1)), Some((j0, j1))) =
        (span(lo[0] - reach, hi[0] + reach, min[0], nx), span(lo[1] - reach, hi[1] + reach, min[1], ny))
    else {
        return;
    };
    let (wx, wy) = (i1 - i0 + 1, j1 - j0 + 1);
    let node = |i: usize, j: usize| [min[0] + i as f64 * h, min[1] + j as f64 * h];
    // Unsigned: each edge cut into pieces no longer than `reach`, each piece's box widened by
    // `reach`, every node there measured to the whole edge (the boxes overlap; their union holds
    // every node within `reach` of the edge).
    let mut near = vec![f64::INFINITY; wx * wy];
    for (a, b) in edges(rings) {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let pieces = (len / reach).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let (s, t) = (k as f64 / pieces as f64, (k + 1) as f64 / pieces as f64);
            let p = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let (Some((pi0, pi1)), Some((pj0, pj1))) = (
                span(p[0].min(q[0]) - reach, p[0].max(q[0]) + reach, min[0], nx),
                span(p[1].min(q[1]) - reach, p[1].max(q[1]) + reach, min[1], ny),
            ) else {
                continue;
            };
            for i in pi0.max(i0)..=pi1.min(i1) {
                let column = &mut near[(i - i0) * wy..(i - i0 + 1) * wy];
                for j in pj0.max(j0)..=pj1.min(j1) {
                    let d = &mut column[j - j0];
                    *d = d.min(point_segment_squared(node(i, j), a, b));
                }
            }
        }
    }
    let deepest = -0.5 * (hi[0] - lo[0]).min(hi[1] - lo[1]);
    let mut crossings = Vec::new();
    for i in i0..=i1 {
        let x = node(i, 0)[0];
        // Where the column's line crosses the rings (half-open in x, so a vertex counts once).
        crossings.clear();
        crossings.extend(
            edges(rings)
                .filter(|(a, b)| (a[0] <= x) != (b[0] <= x))
                .map(|(a, b)| a[1] + (x - a[0]) * (b[1] - a[1]) / (b[0] - a[0])),
        );
        crossings.sort_by(f64::total_cmp);
        let mut next = 0;
        for j in j0..=j1 {
            let y = node(i, j)[1];
            while next < crossings.len() && crossings[next] <= y {
                next += 1;
            }
            let inside = next % 2 == 1;
            let d2 = near[(i - i0) * wy + (j - j0)];
            let d = match (d2.is_finite(), inside) {
                (true, false) => d2.sqrt(),
                (true, true) => -d2.sqrt(),
                (false, true) => deepest.min(-reach),
                (false, false) => continue,
            };
            let v = &mut values[i * ny + j];
            *v = v.min(d as f32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Obstacle, ObstacleShape};

    /// Against the polygon's own signed distance (parry's outline, point-in-polygon) at every node
    /// within reach of its edges, a hole and a concave notch included; deeper inside, a lower bound.
    #[test]
    fn the_edges_give_the_polygons_signed_distance_near_them() {
        let outer = vec![[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [15.0, 8.0], [0.0, 20.0]];
        let hole = vec![[4.0, 3.0], [9.0, 3.0], [9.0, 6.0], [4.0, 6.0]];
        let o = Obstacle::new(ObstacleShape::Polygon { vertices: outer.clone(), holes: vec![hole.clone()] }).unwrap();
        let grid = Grid { min: [-6.3, -5.1], h: 0.25, nx: 180, ny: 130 };
        let reach = 2.5;
        let mut values = vec![f32::INFINITY; grid.nx * grid.ny];
        lower(&mut values, grid, &[&outer, &hole], reach);
        let (mut near, mut deep) = (0, 0);
        for i in 0..grid.nx {
            for j in 0..grid.ny {
                let (x, y) = (grid.min[0] + i as f64 * grid.h, grid.min[1] + j as f64 * grid.h);
                let exact = o.signed_distance(x, y);
                let v = values[i * grid.ny + j] as f64;
                if exact.abs() <= reach {
                    assert!((v - exact).abs() < 1e-5, "({x}, {y}): {v} vs {exact}");
                    near += 1;
                } else if exact < 0.0 {
                    assert!(v <= exact + 1e-5, "({x}, {y}) deep inside: {v} above {exact}");
                    deep += 1;
                } else {
                    // Measured to some edge or to none: past reach either way, where the field's cap
                    // (below reach) decides.
                    assert!(v > reach, "({x}, {y}) far outside was lowered to {v}");
                }
            }
        }
        assert!(near > 3000 && deep > 100, "{near} nodes near, {deep} deep");
    }
}
