//! The detection sensor (section 7.2, Table 2) and the target memory it feeds.

use rand::Rng;

use super::Simulation;
use crate::memory::Target;

/// A flip gap not drawn yet (see [`Simulation::flip_gap`]).
pub(super) const GAP_UNDRAWN: u64 = u64::MAX;

/// Cells before the next misclassification, for `ln(1 - q)` = `ln_keep` of a sensor that
/// misclassifies each cell with probability `q`: Geometric(q) on {0, 1, ...} by inversion,
/// `floor(ln U / ln(1 - q))` with `U` uniform on (0, 1] in steps of 2^-53, so
/// `P(gap >= k) = (1 - q)^k` to within 2^-53. `None` for `q = 0` (never misclassifies).
pub(super) fn flip_gap(rng: &mut impl Rng, ln_keep: Option<f64>) -> u64 {
    let Some(ln_keep) = ln_keep else {
        return GAP_UNDRAWN - 1;
    };
    #[allow(clippy::cast_precision_loss, reason = "53-bit integer, exact in f64")]
    let u = ((rng.next_u64() >> 11) + 1) as f64 * (1.0 / 9_007_199_254_740_992.0);
    // `as` floors the non-negative quotient and saturates; -inf (q = 1) gives 0.
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "non-negative, saturating"
    )]
    let gap = (libm::log(u) / ln_keep) as u64;
    gap.min(GAP_UNDRAWN - 1)
}

/// A view's buffer: 49 positions plus the 8 bytes a chunk writes past what it fills.
pub(super) const VIEW_SLOTS: usize = 49 + 8;

/// For each 7-bit mask: the positions of its set bits, ascending, one per byte from the
/// lowest, and their count in the top byte.
static CHUNK_BITS: [u64; 128] = {
    let mut table = [0u64; 128];
    let mut mask = 0;
    while mask < 128 {
        let mut entry = 0u64;
        let mut count = 0u64;
        let mut k = 0;
        while k < 7 {
            if mask >> k & 1 == 1 {
                entry |= (k as u64) << (8 * count);
                count += 1;
            }
            k += 1;
        }
        table[mask] = entry | count << 56;
        mask += 1;
    }
    table
};

/// Entry `mask` of [`CHUNK_BITS`] (for the tests).
#[cfg(test)]
pub(super) fn chunk_bits_entry(mask: usize) -> u64 {
    CHUNK_BITS[mask]
}

/// For each FOV index (patch widths 1, 3, 5, 7), (row, column) of each patch position: the
/// detector turns a view into cells without a division.
static VIEW_COLUMNS: [[(u8, u8); 49]; 4] = {
    let mut table = [[(0u8, 0u8); 49]; 4];
    let mut fov = 0;
    while fov < 4 {
        let w = 2 * fov + 1;
        let mut p = 0;
        while p < w * w {
            table[fov][p] = ((p / w) as u8, (p % w) as u8);
            p += 1;
        }
        fov += 1;
    }
    table
};

impl Simulation {
    /// Samples `i`'s detection sensor: every not-yet-evaluated rock in the k x k patch is
    /// classified (valued with probability PODS; see `detection.false_positives`).
    ///
    /// Each classified cell is an independent Bernoulli trial that misclassifies with
    /// probability `1 - PODS`. Rather than one draw per cell, the sensor keeps, per FOV, the
    /// number of cells until its next misclassification (a geometric gap, [`flip_gap`]) and
    /// draws only at misclassifications: about 0.5 draws per 49-cell view instead of 49. The
    /// gap carries over from view to view, which is exact because the trials are
    /// independent (the geometric law is memoryless), and each FOV has its own gap because
    /// each has its own PODS.
    ///
    /// The patch is read as two bit masks, bit `p` for patch position `p` (row-major,
    /// at most 49 bits): the rocks not evaluated, and of those the valued. A
    /// misclassification flips one bit of what is seen: the gap-th classified cell not yet
    /// passed, with the draws in cell order, as a cell-by-cell sensor's would be. Most
    /// views have none, and then the whole patch costs one population count.
    pub(super) fn sample_view(&mut self, i: u32) {
        let iu = i as usize;
        let [x, y, z] = self.pos[iu];
        let (x, y) = (i32::from(x), i32::from(y));
        let fov = self.fov[iu] as usize;
        let half = [0i32, 1, 2, 3][fov];
        if u32::from(z) > self.p.max_altitude {
            // Too high to see the base (`detection.max_altitude_voxels`): an empty view,
            // and no draw (the misclassification gap waits for the next real view).
            self.view_len = 0;
            self.view_corner = [x - half, y - half];
            self.view_fov = fov;
            self.view_of = i;
            return;
        }
        let width = 2 * half + 1;
        #[allow(clippy::cast_sign_loss, reason = "a width is 1 to 7")]
        let width_u32 = width as u32;
        let size = i32::from(self.p.size);
        let ln_keep = self.p.ln_keep[fov];
        let mut gap = self.flip_gap[iu][fov];
        if gap == GAP_UNDRAWN {
            gap = flip_gap(&mut self.rngs[iu], ln_keep);
        }
        // The patch clipped to the world; cells outside it read 0.
        let (x0, x1) = ((x - half).max(0), (x + half).min(size - 1));
        let (y0, y1) = ((y - half).max(0), (y + half).min(size - 1));
        let (mut classified, mut valued) = (0u64, 0u64);
        // Patch position of the row's first cell in the world.
        #[allow(clippy::cast_sign_loss, reason = "clipped to the world")]
        let mut at = ((y0 - (y - half)) * width + (x0 - (x - half))) as u32;
        for yy in y0..=y1 {
            #[allow(clippy::cast_sign_loss, reason = "clipped to the world")]
            let (c, v) = self.world.row_bits(yy as u32, x0 as u32, x1 as u32);
            classified |= c << at;
            valued |= v << at;
            at += width_u32;
        }
        let mut seen = valued;
        let n_classified = u64::from(classified.count_ones());
        if gap >= n_classified {
            gap -= n_classified;
        } else {
            let mut ahead = classified;
            // Invariant: gap < the number of cells ahead, so the gap-th of them exists.
            loop {
                let mut from = ahead;
                for _ in 0..gap {
                    from &= from - 1;
                }
                let cell = from & from.wrapping_neg();
                if valued & cell != 0 {
                    seen &= !cell;
                } else if self.p.false_positives {
                    seen |= cell;
                }
                ahead = from & !cell;
                gap = flip_gap(&mut self.rngs[iu], ln_keep);
                let n_ahead = u64::from(ahead.count_ones());
                if gap >= n_ahead {
                    gap -= n_ahead;
                    break;
                }
            }
        }
        // The positions seen, from each 7-bit chunk of the patch's mask: every slot a chunk
        // can fill is written and the length advances by the number seen, so no branch
        // depends on the rocks (1, 2, 4 or 7 chunks, a count fixed by the FOV).
        let mut n_seen = 0;
        for chunk in 0..u64::from((width_u32 * width_u32).div_ceil(7)) {
            let entry = CHUNK_BITS[(seen >> (7 * chunk)) as usize & 127];
            // Byte j of `entry` is the j-th set bit of the chunk (below 7), and adding the
            // chunk's first position (below 49) to each byte carries into none.
            let positions = (entry & (u64::MAX >> 8)) + 7 * chunk * 0x0001_0101_0101_0101;
            self.view_valued[n_seen..n_seen + 8].copy_from_slice(&positions.to_le_bytes());
            n_seen += (entry >> 56) as usize;
        }
        self.view_len = n_seen;
        self.view_corner = [x - half, y - half];
        self.view_fov = fov;
        self.flip_gap[iu][fov] = gap;
        self.view_of = i;
    }

    /// The rocks `i`'s sensor classifies as valued this iteration (sampling it if the
    /// controller did not), in row-major scan order, as targets detected by `i`, into `out`.
    pub(super) fn scan(&mut self, i: u32, out: &mut Vec<Target>) {
        if self.view_of != i {
            self.sample_view(i);
        }
        out.clear();
        let size = i32::from(self.p.size);
        let [cx, cy] = self.view_corner;
        let cols = &VIEW_COLUMNS[self.view_fov];
        out.extend(self.view_valued[..self.view_len].iter().map(|&p| {
            let (row, col) = cols[usize::from(p)];
            let (x, y) = (cx + i32::from(col), cy + i32::from(row));
            #[allow(clippy::cast_sign_loss, reason = "a cell of the world")]
            let cell = (x + y * size) as u32;
            Target {
                cell,
                x,
                y,
                detector: i,
                shared: false,
            }
        }));
    }

    /// Patch positions seen valued by the last sample.
    #[cfg(test)]
    pub(super) fn view_valued(&self) -> &[u8] {
        &self.view_valued[..self.view_len]
    }

    /// Adds a target to `i`'s memory (see [`crate::memory::TargetMemory::learn`]).
    pub(super) fn learn_target(&mut self, i: u32, cell: u32, detector: u32, shared: bool) -> bool {
        let size = u32::from(self.p.size);
        let t = Target {
            cell,
            x: (cell % size) as i32,
            y: (cell / size) as i32,
            detector,
            shared,
        };
        let [px, py, _] = self.pos[i as usize];
        self.targets.learn(i, t, i32::from(px), i32::from(py))
    }

    /// The voxel of a base cell's rock.
    pub(super) fn cell_voxel(&self, cell: u32) -> [u16; 3] {
        let size = u32::from(self.p.size);
        [(cell % size) as u16, (cell / size) as u16, 0]
    }
}
