//! Flight on the voxel lattice along a real direction.
//!
//! Every flight (exploring along a heading, flying to a rock, flying home) moves by an
//! integer voxel step of Euclidean length at most `agents.max_move_voxels` per iteration.
//! The step is the lattice point of that ball nearest to where the explorer's true,
//! continuous position would be after a full-length move, and the difference is carried to
//! the next iteration (as a line-drawing algorithm carries its error term). So the voxel
//! path stays within about a voxel of the straight line, whatever the direction, instead of
//! repeating one rounded integer step for ever.
//!
//! The lattice bounds the speed: no integer step of length <= 3 advances more than
//! `2 * sqrt(2) ~ 2.83` voxels along an xy diagonal (the steps (2, 2, 0) and (2, 2, +-1)) or
//! `5 / sqrt(3) ~ 2.89` along a space diagonal, while an axis allows the full 3. The carried
//! lag along the direction is capped ([`ALONG_LAG_VOXELS`]) so that it cannot grow where
//! the lattice is slower than 3; flights then advance at 94-100% of the fastest speed the
//! lattice allows in their direction.

use rand::RngExt;

use super::Simulation;
use crate::rng::SimRng;

/// How far (voxels) the true position may run ahead of the voxel along the direction of
/// flight. A lag lets the nearest-lattice-point rule pick the longest steps where the
/// lattice is slower than the heading; without a cap it would grow without bound there.
pub const ALONG_LAG_VOXELS: f64 = 1.0;
/// How far the voxel may overshoot the true position along the direction of flight.
const ALONG_LEAD_VOXELS: f64 = 0.5;
/// A carry never exceeds this length (a guard; flights that are not blocked stay far below).
const MAX_CARRY_VOXELS: f64 = 3.0;

/// A uniformly random unit vector (rejection from the cube).
pub fn random_heading(rng: &mut SimRng) -> [f64; 3] {
    loop {
        let v = [0; 3].map(|_: u8| rng.random::<f64>() * 2.0 - 1.0);
        let n2 = dot(v, v);
        if n2 > 1e-6 && n2 <= 1.0 {
            let n = n2.sqrt();
            return v.map(|c| c / n);
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The integer step nearest to `want` among the steps `s` with `|s| <= max_len` and
/// `lo[a] <= s[a] <= hi[a]` (`lo <= 0 <= hi`; ties: the first in x-, then y-, then z-major
/// order of the candidates). The candidates are the 3 x 3 x 3 lattice points around `want`
/// brought into the bounds and pulled onto the ball, which hold the nearest feasible point
/// (checked against a search of the whole ball in the tests). The zero step is always
/// feasible.
#[must_use]
pub fn lattice_step(want: [f64; 3], max_len: f64, lo: [i32; 3], hi: [i32; 3]) -> [i32; 3] {
    let r2 = max_len * max_len + 1e-9;
    // The lattice point nearest to `want` is its rounding; when that is feasible it is the
    // answer. Fractions near one half are left to the search, whose order breaks the tie.
    let rounded = want.map(round_to_int);
    if rounded
        .iter()
        .zip(&want)
        .all(|(&r, w)| ((f64::from(r) - w).abs() - 0.5).abs() > 1e-9)
    {
        let s = rounded;
        let len2 = f64::from(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
        if len2 <= r2 && (0..3).all(|a| lo[a] <= s[a] && s[a] <= hi[a]) {
            return s;
        }
    }
    // Near the feasible point nearest to `want`: clamped into the bounds, then pulled onto
    // the ball (the box holds the origin, so the pull keeps it inside the bounds).
    let boxed = [0, 1, 2].map(|a| want[a].clamp(f64::from(lo[a]), f64::from(hi[a])));
    let len2 = dot(boxed, boxed);
    let aim = if len2 > max_len * max_len {
        let k = max_len / len2.sqrt();
        boxed.map(|c| c * k)
    } else {
        boxed
    };
    let base = aim.map(|c| round_to_int(c) - 1);
    // Per axis, the candidates' squared offsets from `want`: the distance of a candidate is
    // `(ex + ey) + ez`, the sum `dot` forms, so the same bits.
    let sq = |a: usize, c: i32| {
        let e = want[a] - f64::from(c);
        e * e
    };
    let mut best = [0; 3];
    let mut best_d2 = (sq(0, 0) + sq(1, 0)) + sq(2, 0);
    let ez = [0, 1, 2].map(|dz| sq(2, base[2] + dz));
    for dx in 0..3 {
        let x = base[0] + dx;
        if x < lo[0] || x > hi[0] {
            continue;
        }
        let ex = sq(0, x);
        for dy in 0..3 {
            let y = base[1] + dy;
            if y < lo[1] || y > hi[1] {
                continue;
            }
            let exy = ex + sq(1, y);
            let xy2 = x * x + y * y;
            for (z, &ez) in (base[2]..).zip(&ez) {
                if z < lo[2] || z > hi[2] || f64::from(xy2 + z * z) > r2 {
                    continue;
                }
                let d = exy + ez;
                if d < best_d2 {
                    best = [x, y, z];
                    best_d2 = d;
                }
            }
        }
    }
    best
}

/// `x.round() as i32` (halves away from zero), without the libm call the baseline x86-64
/// makes for `round`: adding the largest double below one half, with the sign of `x`, and
/// truncating is exact for `|x| < 2^52` (LLVM's own lowering where the CPU can truncate).
#[must_use]
#[allow(
    clippy::cast_possible_truncation,
    reason = "a step component, far inside i32; NaN gives 0 as `round() as i32` does"
)]
pub fn round_to_int(x: f64) -> i32 {
    const BELOW_HALF: f64 = 0.499_999_999_999_999_94;
    (x + BELOW_HALF.copysign(x)) as i32
}

/// The carry after a move: what is left of `want` once `moved` was flown, with the part
/// along `dir` kept within [-lead, lag] (see [`ALONG_LAG_VOXELS`]) and the whole bounded.
fn next_carry(want: [f64; 3], moved: [i32; 3], dir: [f64; 3]) -> [f64; 3] {
    let rest = [0, 1, 2].map(|a| want[a] - f64::from(moved[a]));
    let along = dot(rest, dir);
    let kept = along.clamp(-ALONG_LEAD_VOXELS, ALONG_LAG_VOXELS);
    let mut carry = [0, 1, 2].map(|a| rest[a] + (kept - along) * dir[a]);
    let len = dot(carry, carry).sqrt();
    if len > MAX_CARRY_VOXELS {
        carry = carry.map(|c| c * MAX_CARRY_VOXELS / len);
    }
    carry
}

impl Simulation {
    /// Bounds of a step from `from` that stays inside the world.
    fn step_bounds(&self, from: [u16; 3]) -> ([i32; 3], [i32; 3]) {
        let max = i32::from(self.p.size) - 1;
        (
            from.map(|c| -i32::from(c)),
            from.map(|c| max - i32::from(c)),
        )
    }

    /// One iteration of flight from the true position toward `want` (relative to the
    /// voxel), along unit direction `dir`; updates the carry. Returns the voxel reached.
    fn fly_step(&mut self, i: u32, want: [f64; 3], dir: [f64; 3]) -> Option<[u16; 3]> {
        let iu = i as usize;
        let from = self.pos[iu];
        let (lo, hi) = self.step_bounds(from);
        let step = lattice_step(want, self.p.max_move, lo, hi);
        let to = self.try_move(i, from, step);
        let moved = to.map_or([0; 3], |t| {
            [0, 1, 2].map(|a| i32::from(t[a]) - i32::from(from[a]))
        });
        self.carry[iu] = next_carry(want, moved, dir);
        to
    }

    /// Exploring flight (MO2) along the persistent heading, reflecting at the walls: the
    /// true path is mirrored at the wall planes x, y, z = 0 and = size - 1.
    pub(super) fn explore(&mut self, i: u32) {
        let iu = i as usize;
        if self.p.heading_change > 0.0 && self.rngs[iu].random_bool(self.p.heading_change) {
            self.heading[iu] = random_heading(&mut self.rngs[iu]);
        }
        let from = self.pos[iu];
        let max = f64::from(self.p.size) - 1.0;
        let mut next = [0, 1, 2].map(|a| {
            f64::from(from[a]) + self.carry[iu][a] + self.p.max_move * self.heading[iu][a]
        });
        for (a, c) in next.iter_mut().enumerate() {
            if *c > max {
                *c = 2.0 * max - *c;
                self.heading[iu][a] = -self.heading[iu][a];
            } else if *c < 0.0 {
                *c = -*c;
                self.heading[iu][a] = -self.heading[iu][a];
            }
        }
        let want = [0, 1, 2].map(|a| next[a] - f64::from(from[a]));
        self.fly_step(i, want, self.heading[iu]);
    }

    /// Flies `i` toward `goal` by at most `max_move` (stopping short of full voxels).
    /// Returns true once at `goal`; the last step lands on it exactly.
    pub(super) fn fly_to(&mut self, i: u32, goal: [u16; 3]) -> bool {
        let iu = i as usize;
        let from = self.pos[iu];
        if from == goal {
            self.carry[iu] = [0.0; 3];
            return true;
        }
        let rel = [0, 1, 2].map(|a| i32::from(goal[a]) - i32::from(from[a]));
        let r2 = f64::from(rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]);
        if r2 <= self.p.max_move * self.p.max_move + 1e-9 {
            let arrived = self.try_move(i, from, rel) == Some(goal);
            if arrived {
                self.carry[iu] = [0.0; 3];
            }
            return arrived;
        }
        // Aim from the true position, so the carried remainder keeps the line straight.
        let c = self.carry[iu];
        let to_goal = [0, 1, 2].map(|a| f64::from(rel[a]) - c[a]);
        let len = dot(to_goal, to_goal).sqrt();
        let dir = to_goal.map(|x| x / len);
        let want = [0, 1, 2].map(|a| c[a] + self.p.max_move.min(len) * dir[a]);
        self.fly_step(i, want, dir) == Some(goal)
    }

    /// Tries the full step, then shorter ones along it, into a voxel with room.
    fn try_move(&mut self, i: u32, from: [u16; 3], step: [i32; 3]) -> Option<[u16; 3]> {
        let iu = i as usize;
        let max = i32::from(self.p.size) - 1;
        let longest = step.iter().map(|s| s.abs()).max().unwrap_or(0);
        if longest == 0 {
            return None;
        }
        for k in (1..=longest).rev() {
            // The full step first, without the divisions of the shorter ones.
            let to = [0, 1, 2].map(|a| {
                let s = if k == longest {
                    step[a]
                } else {
                    step[a] * k / longest
                };
                (i32::from(from[a]) + s).clamp(0, max) as u16
            });
            if to == from {
                continue;
            }
            if to == self.lander || self.occupancy.get(to) < self.p.max_per_voxel {
                if from != self.lander {
                    self.occupancy.remove(from);
                }
                if to != self.lander {
                    self.occupancy.add(to);
                }
                self.pos[iu] = to;
                self.grid.place(i, to);
                return Some(to);
            }
        }
        None
    }
}
