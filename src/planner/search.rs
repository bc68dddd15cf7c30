//! How a planning cycle searches its candidate grid: every candidate, or coarse to fine.
//!
//! Nine in ten of the hybrid's candidates combine a lateral speed with a turn rate (below the
//! transition speed on the paper's grid: 16 forward speeds x 10 lateral x 40 rates), and each
//! costs two rollouts. The coarse-to-fine search (the default) rolls out, first, all of both subsets
//! (vy = 0, the non-holonomic commands, and omega = 0, the holonomic ones), the fallbacks, and the
//! combined commands at every `STRIDE`-th turn rate and every `LATERAL_STRIDE`-th lateral speed
//! (and the extremes of each: the hardest turns, the fastest sidesteps); then, round by round, the
//! unevaluated grid neighbours of the best candidates that can still stop (same vx, vy within
//! `LATERAL_STRIDE - 1` steps, omega within `STRIDE - 1`), until a round adds nothing. The grid stays
//! the paper's and the subsets are searched whole, so the hybrid's choice never scores below either
//! subset's best in the same cycle; what it may miss is a combined command better than every
//! first-pass command near it (docs/planner.md, "The search").

use serde::{Deserialize, Serialize};

use crate::vehicle::Command;
use crate::window::Resolution;

/// How the candidate grid is searched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Search {
    /// Both subsets whole, the combined commands coarse to fine (default).
    #[default]
    CoarseToFine,
    /// Every candidate: the paper's DWA.
    Exhaustive,
}

/// Every this many turn-rate steps, and every this many lateral-speed steps, a combined command is
/// in the first pass.
pub const STRIDE: i64 = 5;
pub const LATERAL_STRIDE: i64 = 3;
/// Refinement grows around this many of the best candidates that can still stop, per round.
pub const SEEDS: usize = 4;
/// At most this many refinement rounds.
pub const ROUNDS: usize = 6;

/// A command's place on the grid (the grid is anchored at zero, `window::grid`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Cell(i64, i64, i64);

fn cell(c: &Command, res: Resolution) -> Cell {
    Cell((c.vx / res.speed).round() as i64, (c.vy / res.speed).round() as i64, (c.omega / res.turn_rate).round() as i64)
}

/// The candidates the first pass leaves out, to be taken up by [`Refinement::around`]: a dense
/// grid over the cycle's cells (a few thousand), since hashing them cost more than rolling out a
/// tenth of them.
pub struct Refinement {
    res: Resolution,
    low: Cell,
    size: (usize, usize, usize),
    later: Vec<Option<Command>>,
    remaining: usize,
}

impl Refinement {
    /// Splits `candidates` in place: what stays is the first pass, in the same order; the rest is
    /// kept for refinement. `Search::Exhaustive` keeps everything in the first pass.
    pub fn split(search: Search, candidates: &mut Vec<Command>, res: Resolution, fallbacks: &[Command]) -> Self {
        let none = Refinement { res, low: Cell(0, 0, 0), size: (0, 0, 0), later: Vec::new(), remaining: 0 };
        if search == Search::Exhaustive || candidates.is_empty() {
            return none;
        }
        let cells: Vec<Cell> = candidates.iter().map(|c| cell(c, res)).collect();
        let low = cells.iter().fold(cells[0], |a, b| Cell(a.0.min(b.0), a.1.min(b.1), a.2.min(b.2)));
        let high = cells.iter().fold(cells[0], |a, b| Cell(a.0.max(b.0), a.1.max(b.1), a.2.max(b.2)));
        let size = ((high.0 - low.0 + 1) as usize, (high.1 - low.1 + 1) as usize, (high.2 - low.2 + 1) as usize);
        // The extremes (the hardest turns either way in each (vx, vy) row, the fastest sidesteps at
        // each vx) are in the first pass whatever the stride.
        let (mut rates, mut laterals) =
            (vec![(i64::MAX, i64::MIN); size.0 * size.1], vec![(i64::MAX, i64::MIN); size.0]);
        let row = |c: &Cell| (c.0 - low.0) as usize * size.1 + (c.1 - low.1) as usize;
        for c in &cells {
            let (r, l) = (&mut rates[row(c)], &mut laterals[(c.0 - low.0) as usize]);
            *r = (r.0.min(c.2), r.1.max(c.2));
            *l = (l.0.min(c.1), l.1.max(c.1));
        }
        let mut split = Refinement { later: vec![None; size.0 * size.1 * size.2], low, size, ..none };
        let mut k = 0;
        candidates.retain(|c| {
            let Cell(x, y, w) = cells[k];
            k += 1;
            let ((lo, hi), (left, right)) = (rates[row(&Cell(x, y, w))], laterals[(x - low.0) as usize]);
            let coarse =
                (w % STRIDE == 0 || w == lo || w == hi) && (y % LATERAL_STRIDE == 0 || y == left || y == right);
            let first = c.vy == 0.0 || c.omega == 0.0 || coarse || fallbacks.contains(c);
            if !first {
                let i = split.index(Cell(x, y, w)).expect("inside the grid");
                split.later[i] = Some(*c);
                split.remaining += 1;
            }
            first
        });
        split
    }

    fn index(&self, Cell(x, y, w): Cell) -> Option<usize> {
        let (x, y, w) = (x - self.low.0, y - self.low.1, w - self.low.2);
        let inside = (0..self.size.0 as i64).contains(&x)
            && (0..self.size.1 as i64).contains(&y)
            && (0..self.size.2 as i64).contains(&w);
        inside.then(|| (x as usize * self.size.1 + y as usize) * self.size.2 + w as usize)
    }

    /// The unevaluated grid neighbours of `c` (same vx, vy within `LATERAL_STRIDE - 1` steps, omega
    /// within `STRIDE - 1`), taken out of the pool and appended to `out` in the candidates' order
    /// (vx, vy, omega ascending, so that the fan shares tables).
    pub fn around(&mut self, c: &Command, out: &mut Vec<Command>) {
        if self.remaining == 0 {
            return;
        }
        let Cell(x, y, w) = cell(c, self.res);
        for dy in -(LATERAL_STRIDE - 1)..=(LATERAL_STRIDE - 1) {
            for dw in -(STRIDE - 1)..=(STRIDE - 1) {
                if let Some(n) = self.index(Cell(x, y + dy, w + dw)).and_then(|i| self.later[i].take()) {
                    self.remaining -= 1;
                    out.push(n);
                }
            }
        }
    }

    /// Candidates not yet evaluated.
    pub fn remaining(&self) -> usize {
        self.remaining
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::EnvelopeReading;
    use crate::vehicle::{Response, Vehicle, Velocity};
    use crate::window::{self, Mode};

    #[test]
    fn the_first_pass_holds_both_subsets_whole_and_every_candidate_is_reachable() {
        let v = Vehicle::default();
        let r = Response::new(&v, 0.2, EnvelopeReading::Coordinated);
        let res = Resolution { speed: 1.0, turn_rate: 1f64.to_radians() };
        let mut all = Vec::new();
        window::candidates(Mode::Hybrid, &r, &Velocity::ZERO, res, 5.0, &mut all);
        let mut first = all.clone();
        let mut refinement =
            Refinement::split(Search::CoarseToFine, &mut first, res, &window::fallbacks(Mode::Hybrid, &v));
        assert_eq!(first.len() + refinement.remaining(), all.len());
        for c in &all {
            if c.vy == 0.0 || c.omega == 0.0 {
                assert!(first.contains(c), "{c:?} belongs to a subset");
            }
        }
        // About a fifth of the cycle's candidates, and the hardest turns either way in every row.
        assert!(first.len() * 4 < all.len(), "{} of {}", first.len(), all.len());
        assert!(
            first.contains(&Velocity::new(10.0, 3.0, 20f64.to_radians()))
                && first.contains(&Velocity::new(10.0, 3.0, -20f64.to_radians()))
        );
        // Refining around a first-pass command adds the candidates of its box that the first pass
        // left out, once each.
        let centre = Velocity::new(10.0, 3.0, 10f64.to_radians());
        assert!(first.contains(&centre));
        let in_box = |c: &Command| {
            c.vx == 10.0
                && (c.vy - 3.0).abs() < LATERAL_STRIDE as f64
                && (c.omega.to_degrees() - 10.0).abs() < STRIDE as f64 - 0.5
        };
        let expected: Vec<Command> = all.iter().filter(|c| in_box(c) && !first.contains(c)).copied().collect();
        let mut out = Vec::new();
        refinement.around(&centre, &mut out);
        assert!(!expected.is_empty() && out == expected, "{out:?}");
        refinement.around(&centre, &mut out);
        assert_eq!(out.len(), expected.len(), "taken once");
        let mut exhaustive = all.clone();
        assert_eq!(Refinement::split(Search::Exhaustive, &mut exhaustive, res, &[]).remaining(), 0);
        assert_eq!(exhaustive, all);
    }
}
