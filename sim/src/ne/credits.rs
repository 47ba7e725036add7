//! What a lifetime credits each unit of fitness (a genotype, or a CONE neuron), and the
//! repeatability of that fitness across the unit's own tests.

use super::{Population, pearson};
use crate::neural::HIDDEN;

/// The credits a lifetime gives each unit of fitness (a genotype, or a CONE neuron): their
/// sum and count, and the same split by the unit's own test number, odd (1st, 3rd, ...)
/// and even, for the repeatability.
pub(super) struct Credits {
    pub(super) sum: Vec<f64>,
    pub(super) count: Vec<u32>,
    pub(super) odd: Vec<f64>,
    pub(super) even: Vec<f64>,
}

impl Credits {
    pub(super) fn new(slots: usize) -> Self {
        Self {
            sum: vec![0.0; slots],
            count: vec![0; slots],
            odd: vec![0.0; slots],
            even: vec![0.0; slots],
        }
    }

    fn add(&mut self, unit: usize, credit: f64) {
        if self.count[unit].is_multiple_of(2) {
            self.odd[unit] += credit;
        } else {
            self.even[unit] += credit;
        }
        self.sum[unit] += credit;
        self.count[unit] += 1;
    }

    /// Adds one epoch's credits to the genotypes that earned them. Conventional and random
    /// search: controller genotype `used[a][0]` gets agent a's credit. CONE (fitness
    /// sharing, 4.2): each of the `HIDDEN` neurons of agent a's controller gets credit /
    /// `HIDDEN`.
    pub(super) fn accumulate(
        &mut self,
        pop: &Population,
        m: usize,
        used: &[Vec<usize>],
        credits: &[f64],
    ) {
        for (a, u) in used.iter().enumerate() {
            let credit = credits[a];
            match pop {
                Population::Conventional(_) | Population::RandomSearch(..) => {
                    self.add(u[0], credit);
                }
                Population::Cone(_) => {
                    for &k in u {
                        self.add(a * m + k, credit / HIDDEN as f64);
                    }
                }
            }
        }
    }

    /// Mean credit per unit; -inf for a unit never tested.
    pub(super) fn fitness(&self) -> Vec<f64> {
        self.sum
            .iter()
            .zip(&self.count)
            .map(|(s, &c)| {
                if c == 0 {
                    f64::NEG_INFINITY
                } else {
                    s / f64::from(c)
                }
            })
            .collect()
    }

    /// The mean credit of unit `u`'s odd-numbered and even-numbered tests, if it was tested
    /// at least twice.
    fn halves(&self, u: usize) -> Option<(f64, f64)> {
        let c = self.count[u];
        (c >= 2).then(|| {
            (
                self.odd[u] / f64::from(c.div_ceil(2)),
                self.even[u] / f64::from(c / 2),
            )
        })
    }

    /// The halves of units `range` that were tested at least twice.
    fn halves_of(&self, range: std::ops::Range<usize>) -> Vec<(f64, f64)> {
        range.filter_map(|u| self.halves(u)).collect()
    }

    /// Pearson's r between the mean of each unit's odd-numbered and even-numbered tests,
    /// over the units tested at least twice.
    pub(super) fn repeatability(&self) -> Option<f64> {
        pearson(&self.halves_of(0..self.count.len()))
    }

    /// CONE: the repeatability within slots. The units are `m`-neuron sub-populations of
    /// `slot`-neuron slot portions, in order; in each portion with at least two neurons
    /// tested twice, the portion's mean is taken off both halves, and Pearson's r runs over
    /// every such neuron of every portion: does a slot's selection see which of its
    /// neurons is better?
    pub(super) fn repeatability_within_slots(&self, slot: usize) -> Option<f64> {
        let mut pairs = Vec::new();
        for start in (0..self.count.len()).step_by(slot.max(1)) {
            let members = self.halves_of(start..(start + slot).min(self.count.len()));
            if members.len() < 2 {
                continue;
            }
            let (odd, even) = mean_pair(&members);
            pairs.extend(members.iter().map(|&(o, e)| (o - odd, e - even)));
        }
        pearson(&pairs)
    }

    /// CONE: the repeatability between agents: one pair per `m`-neuron sub-population with a
    /// neuron tested twice, the means of its neurons' odd and of their even halves.
    pub(super) fn repeatability_between_agents(&self, m: usize) -> Option<f64> {
        let pairs: Vec<(f64, f64)> = (0..self.count.len())
            .step_by(m.max(1))
            .filter_map(|start| {
                let members = self.halves_of(start..(start + m).min(self.count.len()));
                (!members.is_empty()).then(|| mean_pair(&members))
            })
            .collect();
        pearson(&pairs)
    }
}

/// The mean of each side of `pairs` (not empty).
fn mean_pair(pairs: &[(f64, f64)]) -> (f64, f64) {
    let n = pairs.len() as f64;
    let (a, b) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    (a / n, b / n)
}
