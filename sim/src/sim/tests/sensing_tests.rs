//! The sensor: misclassification statistics (chi-square against the binomial and geometric
//! laws), the cell-by-cell reading, and detection order.

use super::*;

/// Upper-tail p-value of Pearson's chi-square statistic of `observed` against `expected`
/// counts, with `lost_dof` degrees of freedom lost besides the total.
fn chi_square_p(observed: &[f64], expected: &[f64], lost_dof: usize) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    assert_eq!(observed.len(), expected.len());
    assert!(expected.iter().all(|&e| e >= 5.0), "{expected:?}");
    let stat: f64 = observed
        .iter()
        .zip(expected)
        .map(|(o, e)| (o - e) * (o - e) / e)
        .sum();
    let dof = (observed.len() - 1 - lost_dof) as f64;
    1.0 - ChiSquared::new(dof).unwrap().cdf(stat)
}

/// `counts[k]` of a sample against the pmf `pmf(k)`, with the cells of small expectation
/// pooled into their neighbours (the tail into the last kept cell).
fn chi_square_pmf(counts: &[u64], pmf: impl Fn(usize) -> f64) -> f64 {
    let n = counts.iter().sum::<u64>() as f64;
    let (mut obs, mut exp) = (vec![0.0], vec![0.0]);
    for (k, &c) in counts.iter().enumerate() {
        if *exp.last().unwrap() >= 5.0 {
            obs.push(0.0);
            exp.push(0.0);
        }
        *obs.last_mut().unwrap() += c as f64;
        *exp.last_mut().unwrap() += n * pmf(k);
    }
    // Whatever the listed cells miss (the far tail) joins the last one.
    let missing = n - exp.iter().sum::<f64>();
    *exp.last_mut().unwrap() += missing.max(0.0);
    if *exp.last().unwrap() < 5.0 && exp.len() > 1 {
        let (o, e) = (obs.pop().unwrap(), exp.pop().unwrap());
        *obs.last_mut().unwrap() += o;
        *exp.last_mut().unwrap() += e;
    }
    chi_square_p(&obs, &exp, 0)
}

fn binomial_pmf(n: usize, q: f64, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let ln_choose = (1..=k)
        .map(|j| libm::log((n - k + j) as f64 / j as f64))
        .sum::<f64>();
    libm::exp(ln_choose + k as f64 * libm::log(q) + (n - k) as f64 * libm::log(1.0 - q))
}

/// The gaps between misclassifications follow the geometric law of their probability.
#[test]
fn flip_gaps_are_geometric() {
    for q in [0.31, 0.21, 0.11, 0.01, 0.5] {
        for seed in 0..3 {
            let mut rng = rng_for(seed, 0, 0, 7);
            let ln_keep = Some(libm::log1p(-q));
            let mut counts = vec![0u64; 4000];
            for _ in 0..100_000 {
                let g = sensing::flip_gap(&mut rng, ln_keep) as usize;
                counts[g.min(3999)] += 1;
            }
            let p = chi_square_pmf(&counts, |k| (1.0 - q).powi(k as i32) * q);
            assert!(p > 1e-4, "q {q}, seed {seed}: chi-square p {p}");
        }
    }
    // No misclassification at all, and one at every cell.
    let mut rng = rng_for(0, 0, 0, 7);
    assert!(sensing::flip_gap(&mut rng, None) > 1 << 60);
    assert_eq!(sensing::flip_gap(&mut rng, Some(f64::NEG_INFINITY)), 0);
}

/// The sensor seen from outside: one explorer hovering over a hand-made patch of valued and
/// worthless rocks, one already evaluated. Per view the misclassified cells (valued ones not
/// seen, worthless ones seen) must be Binomial(cells, 1 - PODS) for each FOV, two
/// consecutive views of one FOV Binomial(2 cells, 1 - PODS) (the gap carried from view to
/// view must not correlate them), each cell misclassified at the same rate, and the
/// histogram must match the old sampler's (one u32 draw per cell) by a two-sample test.
#[test]
fn sensor_misclassifies_binomially_per_view_and_cell() {
    let mut cfg = Config::uncalibrated();
    cfg.agents.explorers = 1;
    cfg.detection.false_positives = true;
    cfg.detection.pods = [0.69, 0.79, 0.89, 0.9];
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 49);
    let size = sim.p.size as usize;
    place(&mut sim, 0, [100, 100, 40]);
    let patch = |half: usize| -> Vec<usize> {
        let mut cells = Vec::new();
        for y in 100 - half..=100 + half {
            for x in 100 - half..=100 + half {
                cells.push(x + y * size);
            }
        }
        cells
    };
    let mut pattern = rng_for(9, 0, 0, 9);
    for &c in &patch(3) {
        let flags = if rand::RngExt::random_bool(&mut pattern, 0.4) {
            VALUED
        } else {
            0
        };
        sim.world.set_flags(c as u32, flags);
    }
    // Evaluated rocks are not classified: never seen, no trial.
    sim.world
        .set_flags((101 + 100 * size) as u32, VALUED | EVALUATED);
    let flips = |sim: &Simulation, half: usize| -> Vec<bool> {
        patch(half)
            .iter()
            .enumerate()
            .filter(|(_, c)| sim.world.rocks()[**c] & EVALUATED == 0)
            .map(|(k, c)| {
                let seen_valued = sim.view_valued().contains(&(k as u8));
                (sim.world.rocks()[*c] & VALUED != 0) != seen_valued
            })
            .collect()
    };
    let views = 40_000;
    // FOV 49 and 9 interleaved, so each keeps its own gap across the other's views.
    let mut per_view = [vec![0u64; 50], vec![0u64; 50]];
    let mut pairs = vec![0u64; 100];
    let mut per_cell = vec![0u64; 48];
    let mut last49 = None;
    for v in 0..views {
        let fov = if v % 3 == 2 { 1 } else { 3 };
        sim.fov[0] = fov as u8;
        sim.sample_view(0);
        let f = flips(&sim, [0, 1, 2, 3][fov]);
        let k = f.iter().filter(|&&b| b).count();
        per_view[usize::from(fov == 3)][k] += 1;
        if fov == 3 {
            assert_eq!(f.len(), 48);
            for (c, &b) in f.iter().enumerate() {
                per_cell[c] += u64::from(b);
            }
            match last49.take() {
                Some(prev) => pairs[prev + k] += 1,
                None => last49 = Some(k),
            }
        }
    }
    let q49 = 1.0 - 0.9;
    let q9 = 1.0 - 0.79;
    let p = chi_square_pmf(&per_view[1], |k| binomial_pmf(48, q49, k));
    assert!(p > 1e-4, "FOV 49 per view: p {p}, {:?}", &per_view[1][..15]);
    let p = chi_square_pmf(&per_view[0], |k| binomial_pmf(8, q9, k));
    assert!(p > 1e-4, "FOV 9 per view: p {p}, {:?}", &per_view[0][..10]);
    let p = chi_square_pmf(&pairs, |k| binomial_pmf(96, q49, k));
    assert!(p > 1e-4, "FOV 49 view pairs: p {p}, {:?}", &pairs[..20]);
    let n49 = per_view[1].iter().sum::<u64>() as f64;
    let stat: f64 = per_cell
        .iter()
        .map(|&o| (o as f64 - n49 * q49).powi(2) / (n49 * q49 * (1.0 - q49)))
        .sum();
    let p = {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        1.0 - ChiSquared::new(48.0).unwrap().cdf(stat)
    };
    assert!(p > 1e-4, "per cell: p {p}, {per_cell:?}");

    // The old sampler: one uniform u32 per classified cell, misclassified at or above
    // PODS * 2^32.
    let threshold = (0.9f64 * 4_294_967_296.0).round() as u64;
    let mut rng = rng_for(3, 0, 0, 3);
    let mut old = vec![0u64; 50];
    for _ in 0..per_view[1].iter().sum::<u64>() {
        let k = (0..48)
            .filter(|_| u64::from(rand::Rng::next_u32(&mut rng)) >= threshold)
            .count();
        old[k] += 1;
    }
    // Two-sample chi-square on the cells both samples fill.
    let keep: Vec<usize> = (0..50).filter(|&k| old[k] + per_view[1][k] >= 20).collect();
    let (na, nb) = (
        keep.iter().map(|&k| old[k]).sum::<u64>() as f64,
        keep.iter().map(|&k| per_view[1][k]).sum::<u64>() as f64,
    );
    let stat: f64 = keep
        .iter()
        .map(|&k| {
            let (a, b) = (old[k] as f64, per_view[1][k] as f64);
            let e_a = (a + b) * na / (na + nb);
            let e_b = (a + b) * nb / (na + nb);
            (a - e_a).powi(2) / e_a + (b - e_b).powi(2) / e_b
        })
        .sum();
    let p = {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        1.0 - ChiSquared::new((keep.len() - 1) as f64).unwrap().cdf(stat)
    };
    assert!(
        p > 1e-4,
        "old vs new sampler: p {p}\nold {old:?}\nnew {:?}",
        per_view[1]
    );
}

/// The sensor cell by cell, as the model reads (docs/model.md): every cell of the k x k
/// patch in row-major order, off-world cells skipped, each classified (not evaluated) cell
/// one trial, misclassified when the gap reaches 0. The reference for `sample_view`'s
/// clipping and patch masks; it draws gaps with the same `flip_gap`, whose law
/// `flip_gaps_are_geometric` tests.
fn naive_view(
    sim: &Simulation,
    i: usize,
    rng: &mut crate::rng::SimRng,
) -> (Vec<u8>, Vec<u32>, u64) {
    let [x, y, _] = sim.pos[i].map(i32::from);
    let fov = sim.fov[i] as usize;
    let half = [0, 1, 2, 3][fov];
    let width = 2 * half + 1;
    let size = i32::from(sim.p.size);
    let ln_keep = sim.p.ln_keep[fov];
    let mut gap = sim.flip_gap[i][fov];
    if gap == sensing::GAP_UNDRAWN {
        gap = sensing::flip_gap(rng, ln_keep);
    }
    let (mut valued, mut cells) = (Vec::new(), Vec::new());
    for (row, yy) in (y - half..=y + half).enumerate() {
        for (col, xx) in (x - half..=x + half).enumerate() {
            if xx < 0 || yy < 0 || xx >= size || yy >= size {
                continue;
            }
            let cell = (xx + yy * size) as u32;
            let f = sim.world.flags(cell);
            if f & EVALUATED != 0 {
                continue;
            }
            let misclassified = gap == 0;
            gap = if misclassified {
                sensing::flip_gap(rng, ln_keep)
            } else {
                gap - 1
            };
            let seen = if f & VALUED != 0 {
                !misclassified
            } else {
                sim.p.false_positives && misclassified
            };
            if seen {
                valued.push((row * width as usize + col) as u8);
                cells.push(cell);
            }
        }
    }
    (valued, cells, gap)
}

/// `sample_view` against the cell-by-cell sensor, bit for bit (views, cells, the gap left
/// for the next view and the random stream after it): corners, edges and the interior,
/// every FOV, PODS 0 (every cell misclassified), 0.5, 0.9 and 1 with and without false
/// positives, and a different PODS per FOV, evaluated rocks about, thousands of consecutive
/// views so that gaps carry across views and FOVs.
#[test]
fn sensor_matches_the_cell_by_cell_reading() {
    use rand::{Rng, RngExt};
    let mut checked = 0;
    let (mut missed, mut false_seen) = (0, 0);
    let cases = [
        ([0.5; 4], true),
        ([0.9; 4], false),
        ([0.9; 4], true),
        ([1.0; 4], true),
        ([0.0; 4], true),
        ([0.0; 4], false),
        ([0.99, 0.79, 0.6, 0.5], false),
    ];
    for (pods, false_positives) in cases {
        let mut cfg = Config::uncalibrated();
        cfg.agents.explorers = 1;
        cfg.detection.pods = pods;
        cfg.detection.false_positives = false_positives;
        let mut sim = Simulation::new(&cfg, 8, 2, 0, 0, 49);
        let size = u32::from(sim.p.size);
        let mut rng = rng_for(21, 0, 0, 0);
        // Evaluate a tenth of the rocks, valued or not.
        for _ in 0..size * size / 10 {
            let cell = rng.random_range(0..size * size);
            sim.world.insert_flags(cell, EVALUATED);
        }
        let spots = [0, 1, 2, 3, 100, 196, 197, 198, 199];
        for view in 0..4000 {
            let p = [
                spots[rng.random_range(0..9)],
                spots[rng.random_range(0..9)],
                40,
            ];
            place(&mut sim, 0, p);
            sim.fov[0] = rng.random_range(0..4u8);
            let mut want_rng = sim.rngs[0].clone();
            let (valued, cells, gap) = naive_view(&sim, 0, &mut want_rng);
            sim.sample_view(0);
            let fov = sim.fov[0] as usize;
            assert_eq!(sim.view_valued(), valued, "view {view} at {p:?}, fov {fov}");
            // The controller may change the FOV between the sample and the detection.
            sim.fov[0] = (sim.fov[0] + 1) % 4;
            let mut seen = Vec::new();
            sim.scan(0, &mut seen);
            let seen_cells: Vec<u32> = seen.iter().map(|t| t.cell).collect();
            assert_eq!(seen_cells, cells);
            assert!(
                seen.iter()
                    .all(|t| t.cell == (t.x + t.y * size as i32) as u32)
            );
            assert!(seen.iter().all(|t| t.detector == 0 && !t.shared));
            assert_eq!(sim.flip_gap[0][fov], gap);
            assert_eq!(sim.rngs[0].clone().next_u64(), want_rng.next_u64());
            // Both kinds of flip happen: valued rocks missed, unvalued ones seen valued.
            let half = [0i32, 1, 2, 3][fov];
            for yy in i32::from(p[1]) - half..=i32::from(p[1]) + half {
                for xx in i32::from(p[0]) - half..=i32::from(p[0]) + half {
                    if (0..size as i32).contains(&xx) && (0..size as i32).contains(&yy) {
                        let c = (xx + yy * size as i32) as u32;
                        let f = sim.world.flags(c);
                        missed += usize::from(f == VALUED && !cells.contains(&c));
                        false_seen += usize::from(f & VALUED == 0 && cells.contains(&c));
                    }
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 28_000);
    assert!(
        missed > 100 && false_seen > 100,
        "{missed} missed, {false_seen} false"
    );
}

/// The chunk table of the sensor: every 7-bit mask lists its set bits, ascending, and
/// counts them.
#[test]
fn chunk_table_lists_the_set_bits() {
    for mask in 0..128usize {
        let entry = super::sensing::chunk_bits_entry(mask);
        let want: Vec<u64> = (0..7).filter(|k| mask >> k & 1 == 1).collect();
        assert_eq!(
            entry >> 56,
            u64::from(mask.count_ones()),
            "count of {mask:#b}"
        );
        for (j, &k) in want.iter().enumerate() {
            assert_eq!(entry >> (8 * j) & 0xff, k, "bit {j} of {mask:#b}");
        }
    }
}

/// `round_to_int` is `f64::round` (halves away from zero) on random values, on every half
/// and integer of the step range and the doubles either side of them, and on the edges.
#[test]
fn round_to_int_is_std_round() {
    use rand::RngExt;
    let mut values = vec![0.0, -0.0, f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 0.5, -0.5];
    for k in -4000..=4000 {
        let half = f64::from(k) / 2.0;
        let mut below = half;
        let mut above = half;
        for _ in 0..3 {
            below = below.next_down();
            above = above.next_up();
            values.extend([below, above]);
        }
        values.push(half);
    }
    let mut rng = rng_for(23, 0, 0, 0);
    values.extend((0..200_000).map(|_| rng.random_range(-3000.0..3000.0)));
    for x in values {
        #[allow(clippy::cast_possible_truncation, reason = "the reference")]
        let want = x.round() as i32;
        assert_eq!(flight::round_to_int(x), want, "{x:e}");
    }
}

/// Equally close rocks: the detector commits to the first in the sensor's row-major scan
/// (lowest y, then lowest x), whichever of the four around it are valued.
#[test]
fn a_detection_breaks_ties_in_scan_order() {
    let cell = |x: u32, y: u32| x + 200 * y;
    // The four rocks at plane distance 1 from (50, 50), in scan order.
    let around = [cell(50, 49), cell(49, 50), cell(51, 50), cell(50, 51)];
    for subset in 1..16u32 {
        let mut sim = hand_made("algorithm", 1);
        place(&mut sim, 0, [50, 50, 10]);
        let valued: Vec<u32> = (0..4)
            .filter(|k| subset >> k & 1 == 1)
            .map(|k| around[k as usize])
            .collect();
        for &c in &valued {
            sim.world.set_flags(c, VALUED);
        }
        sim.step(&mut Always::new(Activity::Detect));
        assert_eq!(sim.commit_cell[0], valued[0], "valued {valued:?}");
        for &c in &valued[1..] {
            assert!(sim.targets.contains(0, c), "{c} a target");
        }
    }
}

/// `detection.max_altitude_voxels`: an explorer above it sees nothing (its detect finds no
/// rock, however many lie under it); at it, and below, the view is as ever. Every rock under
/// the agent has value and the sensor never errs here (PODS 1), so the view is all of them.
#[test]
fn above_the_sensing_altitude_the_view_is_empty() {
    let mut cfg = Config::uncalibrated();
    cfg.agents.explorers = 1;
    cfg.detection.pods = [1.0; 4];
    cfg.detection.max_altitude_voxels = 20;
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 49);
    for y in 97..=103u32 {
        for x in 97..=103u32 {
            sim.world.set_flags(x + 200 * y, VALUED);
        }
    }
    for (z, seen) in [(21u16, 0usize), (20, 49), (0, 49), (150, 0)] {
        place(&mut sim, 0, [100, 100, z]);
        sim.sample_view(0);
        assert_eq!(sim.view_valued().len(), seen, "altitude {z}");
    }
    // Without the limit (every altitude, the first calibration's default), the view from
    // 150 is the whole patch.
    cfg.detection.max_altitude_voxels = Config::calibrated_1().detection.max_altitude_voxels;
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 49);
    for y in 97..=103u32 {
        for x in 97..=103u32 {
            sim.world.set_flags(x + 200 * y, VALUED);
        }
    }
    place(&mut sim, 0, [100, 100, 150]);
    sim.sample_view(0);
    assert_eq!(sim.view_valued().len(), 49);
}
