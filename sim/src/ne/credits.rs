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

    /// Pearson's r between the mean of each unit's odd-numbered and even-numbered tests,
    /// over the units tested at least twice.
    pub(super) fn repeatability(&self) -> Option<f64> {
        let pairs: Vec<(f64, f64)> = (0..self.count.len())
            .filter(|&u| self.count[u] >= 2)
            .map(|u| {
                let c = self.count[u];
                let odd = f64::from(c.div_ceil(2));
                let even = f64::from(c / 2);
                (self.odd[u] / odd, self.even[u] / even)
            })
            .collect();
        pearson(&pairs)
    }
}
