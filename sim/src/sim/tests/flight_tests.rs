//! Flight: lattice steps, free-heading exploration, goal flights and the walls, against
//! brute-force lattice searches and hand-placed explorers.

use super::*;

/// Every integer point of the ball of radius `r`.
fn ball(r: f64) -> Vec<[i32; 3]> {
    let k = r.floor() as i32;
    let mut out = Vec::new();
    for x in -k..=k {
        for y in -k..=k {
            for z in -k..=k {
                if f64::from(x * x + y * y + z * z) <= r * r + 1e-9 {
                    out.push([x, y, z]);
                }
            }
        }
    }
    out
}

fn d2f(a: [f64; 3], s: [i32; 3]) -> f64 {
    (0..3).map(|k| (a[k] - f64::from(s[k])).powi(2)).sum()
}

#[test]
fn lattice_steps_are_the_nearest_points_of_the_ball() {
    let mut rng = rng_for(7, 0, 0, 0);
    for r in [1.0, 2.5, 3.0, 4.0] {
        let all = ball(r);
        if (r - 3.0).abs() < 1e-9 {
            assert_eq!(all.len(), 123, "lattice points of the radius-3 ball");
        }
        for _ in 0..20_000 {
            use rand::RngExt;
            let want = [0; 3].map(|_: u8| rng.random_range(-1.6 * r..1.6 * r));
            // Bounds as near a wall: sometimes cut one axis.
            let mut lo = [-100; 3];
            let mut hi = [100; 3];
            if rng.random_bool(0.3) {
                let a = rng.random_range(0..3usize);
                lo[a] = -rng.random_range(0..2);
                hi[a] = rng.random_range(0..3);
            }
            let s = lattice_step(want, r, lo, hi);
            let ok = |p: &[i32; 3]| (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a]);
            assert!(all.contains(&s) && ok(&s), "{s:?} outside");
            let best = all
                .iter()
                .filter(|p| ok(p))
                .map(|&p| d2f(want, p))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (d2f(want, s) - best).abs() < 1e-9,
                "r {r} want {want:?}: {s:?} at {} but {best}",
                d2f(want, s)
            );
        }
    }
}

/// The fastest average progress along `h` of steps from the ball (its support function).
fn lattice_speed(h: [f64; 3]) -> f64 {
    ball(3.0)
        .iter()
        .map(|s| (0..3).map(|k| f64::from(s[k]) * h[k]).sum::<f64>())
        .fold(f64::MIN, f64::max)
}

/// One explorer alone in the middle of a large world: no walls or crowding in reach.
fn lone_explorer(discovery: &str) -> Simulation {
    let mut cfg = config(discovery);
    cfg.agents.explorers = 1;
    cfg.world.size_voxels = 1024;
    cfg.world.valued_rocks = 0;
    cfg.world.lander_voxels = [0, 0, 0];
    cfg.agents.battery_units = 1e9;
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 9);
    place(&mut sim, 0, [512, 512, 512]);
    sim
}

#[test]
fn exploring_flight_follows_its_heading() {
    let mut rng = rng_for(11, 0, 0, 0);
    let mut sim = lone_explorer("algorithm");
    let n = 100;
    let trials = 400;
    let mut ratio_sum = 0.0;
    for trial in 0..trials {
        let h = flight::random_heading(&mut rng);
        place(&mut sim, 0, [512, 512, 512]);
        sim.heading[0] = h;
        let start = sim.positions()[0];
        for k in 1..=n {
            let before = sim.positions()[0];
            sim.explore(0);
            let p = sim.positions()[0];
            assert!(dist2(before, p) <= 9.0 + 1e-9, "step {before:?} -> {p:?}");
            // Distance of the voxel from the line through the start along the heading.
            let d = [0, 1, 2].map(|a| f64::from(p[a]) - f64::from(start[a]));
            let along: f64 = (0..3).map(|a| d[a] * h[a]).sum();
            let off2: f64 = (0..3).map(|a| (d[a] - along * h[a]).powi(2)).sum();
            assert!(
                off2.sqrt() <= 2.0,
                "trial {trial} heading {h:?}: {:.2} voxels off the line after {k} moves",
                off2.sqrt()
            );
            if k == n {
                // Nearly as fast as the lattice allows in that direction, never faster than
                // the 3-voxel limit: displacement ~ N x speed x heading.
                let best = lattice_speed(h) * f64::from(n);
                assert!(
                    along >= 0.85 * best && along <= 3.0 * f64::from(n) + 2.0,
                    "trial {trial} heading {h:?}: {along:.1} along, lattice best {best:.1}"
                );
                ratio_sum += along / best;
            }
        }
    }
    let mean = ratio_sum / f64::from(trials);
    assert!(mean > 0.94, "mean speed {mean:.3} of the lattice's best");
}

#[test]
fn an_axis_heading_moves_three_voxels_a_step() {
    let mut sim = lone_explorer("algorithm");
    sim.heading[0] = [0.0, 1.0, 0.0];
    for _ in 0..50 {
        sim.explore(0);
    }
    assert_eq!(
        sim.positions()[0],
        [512, 662, 512],
        "N x 3 x heading exactly"
    );
}

#[test]
fn goal_flights_go_straight_and_land_on_the_goal() {
    use rand::RngExt;
    let mut rng = rng_for(12, 0, 0, 0);
    let mut sim = lone_explorer("algorithm");
    let mut old_total = 0u32;
    let mut new_total = 0u32;
    for trial in 0..300 {
        let start = [0; 3].map(|_: u8| rng.random_range(300..700u16));
        let goal = [0; 3].map(|_: u8| rng.random_range(300..700u16));
        place(&mut sim, 0, start);
        let len = dist2(start, goal).sqrt();
        let u = [0, 1, 2].map(|a| (f64::from(goal[a]) - f64::from(start[a])) / len);
        let mut k = 0;
        while !sim.fly_to(0, goal) {
            k += 1;
            let p = sim.positions()[0];
            let d = [0, 1, 2].map(|a| f64::from(p[a]) - f64::from(start[a]));
            let along: f64 = (0..3).map(|a| d[a] * u[a]).sum();
            let off2: f64 = (0..3).map(|a| (d[a] - along * u[a]).powi(2)).sum();
            assert!(off2.sqrt() <= 2.0, "trial {trial}: {:.2} off", off2.sqrt());
            assert!(k < 1000);
        }
        assert_eq!(sim.positions()[0], goal);
        let iterations = k + 1;
        // No faster than 3 a step, and within 15% of the lattice's best speed.
        let floor = (len / 3.0).ceil() as u32;
        let bound = (len / (0.85 * lattice_speed(u))).ceil() as u32 + 1;
        assert!(
            (floor..=bound).contains(&iterations),
            "trial {trial}: {iterations} iterations for {len:.1} voxels ({floor}..={bound})"
        );
        new_total += iterations;
        old_total += old_flight_iterations(start, goal);
    }
    // The old rule (round the step, truncate it if that is too long) is markedly slower.
    assert!(
        f64::from(new_total) < 0.9 * f64::from(old_total),
        "{new_total} vs {old_total}"
    );
}

/// Iterations the rule before free-heading flight took: round `goal - here` scaled to 3,
/// truncate it when the rounded step is longer than 3.
fn old_flight_iterations(start: [u16; 3], goal: [u16; 3]) -> u32 {
    let mut p = start.map(i32::from);
    let g = goal.map(i32::from);
    let mut k = 0;
    while p != g {
        let d = [0, 1, 2].map(|a| f64::from(g[a] - p[a]));
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let scale = (3.0 / len).min(1.0);
        let r = d.map(|c| (c * scale).round() as i32);
        let s = if r.iter().map(|c| c * c).sum::<i32>() <= 9 {
            r
        } else {
            d.map(|c| (c * scale).trunc() as i32)
        };
        p = [0, 1, 2].map(|a| p[a] + s[a]);
        k += 1;
    }
    k
}

#[test]
fn exploring_reflects_at_the_walls_and_stays_inside() {
    // By hand: from x = 197 heading +x, the true path reaches 200, mirrored at the wall
    // plane x = 199 to 198; the heading turns to -x and the next move is a full 3.
    let cfg = config("algorithm");
    let (mut sim, _) = heuristic_sim(&cfg, "Q", 4);
    place(&mut sim, 0, [197, 100, 100]);
    sim.heading[0] = [1.0, 0.0, 0.0];
    sim.explore(0);
    assert_eq!(sim.positions()[0], [198, 100, 100]);
    assert!((sim.headings()[0][0] + 1.0).abs() < 1e-12);
    sim.explore(0);
    assert_eq!(sim.positions()[0], [195, 100, 100]);
    // Everyone, for 1200 voxels of flight: inside the world, steps of at most 3.
    for _ in 0..400 {
        for i in 0..sim.agent_count() as u32 {
            let before = sim.positions()[i as usize];
            sim.explore(i);
            let p = sim.positions()[i as usize];
            assert!(p.iter().all(|&c| c < 200), "{p:?}");
            assert!(dist2(before, p) <= 9.0 + 1e-9);
        }
    }
}

/// Ties between lattice points (a `want` of halves and integers, where distances are exact)
/// go to the zero step if it is among the nearest, else to the first of the nearest in x-,
/// then y-, then z-major order: checked against the whole ball.
#[test]
#[allow(clippy::float_cmp, reason = "exact dyadic distances")]
fn lattice_step_ties_follow_the_documented_order() {
    use rand::RngExt;
    let mut rng = rng_for(24, 0, 0, 0);
    let all = ball(3.0);
    let mut ties = 0;
    for _ in 0..20_000 {
        let want = [0; 3].map(|_: u8| f64::from(rng.random_range(-10..=10)) / 2.0);
        let s = lattice_step(want, 3.0, [-100; 3], [100; 3]);
        let best = all
            .iter()
            .map(|&p| d2f(want, p))
            .fold(f64::INFINITY, f64::min);
        let mut nearest: Vec<[i32; 3]> = all
            .iter()
            .copied()
            .filter(|&p| d2f(want, p) == best)
            .collect();
        nearest.sort_unstable();
        ties += usize::from(nearest.len() > 1);
        let expected = if nearest.contains(&[0, 0, 0]) {
            [0, 0, 0]
        } else {
            nearest[0]
        };
        assert_eq!(s, expected, "want {want:?}, nearest {nearest:?}");
    }
    assert!(ties > 5000, "only {ties} ties drawn");
}
