//! Simulator benchmarks: agent-steps per second of a heuristic run at each recording level,
//! per-step cost at 100, 1 000 and 10 000 agents (world scaled to constant density), world
//! generation, the neural controller, and one NE run with its epochs on 1 and 2 threads.
//! Run with `cargo bench -p redrock-sim --bench sim`; results in BENCHMARKS.md.

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use redrock_schemas::config::Config;
use redrock_sim::evolution::random_neuron;
use redrock_sim::groups::group_type;
use redrock_sim::heuristic::Heuristic;
use redrock_sim::ne::{NeMethod, NeRun};
use redrock_sim::neural::{HIDDEN, INPUTS, Network, NeuralTeam};
use redrock_sim::record::{HeuristicRun, RecordLevel};
use redrock_sim::rng::{rng_for, stream};
use redrock_sim::sim::Simulation;
use redrock_sim::world::World;

fn recorded_run(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("heuristic_100_agents_2500_iterations");
    group.sample_size(20);
    group.throughput(Throughput::Elements(100 * 2500));
    for level in [
        RecordLevel::Summary,
        RecordLevel::Events,
        RecordLevel::Frames,
    ] {
        let run = HeuristicRun {
            config: Config::default(),
            group: group_type("Q").expect("Q exists"),
            structure: 7,
            seed: 1,
            record: level,
            frame_stride: 1,
        };
        let out = dir.path().join(format!("{level:?}.mcap"));
        run.execute(&out, |_| {}).expect("run records");
        let bytes = std::fs::metadata(&out).expect("written").len();
        eprintln!(
            "{level:?}: {bytes} bytes on disk, {:.3} bytes per agent-iteration",
            bytes as f64 / 250_000.0
        );
        group.bench_function(
            BenchmarkId::new("record", format!("{level:?}").to_lowercase()),
            |b| {
                b.iter(|| run.execute(&out, |_| {}).expect("run records"));
            },
        );
    }
    group.finish();
}

fn scaled_config(agents: u32) -> Config {
    let mut cfg = Config::default();
    let scale = f64::from(agents) / 100.0;
    let size = (200.0 * libm::cbrt(scale)).round() as u32;
    cfg.agents.explorers = agents;
    cfg.world.size_voxels = size;
    cfg.world.valued_rocks = (10_000.0 * (f64::from(size) / 200.0).powi(2)).round() as u32;
    cfg.world.lander_voxels = [size / 2, size / 2, 0];
    cfg
}

const ITERATIONS: u32 = 500;

fn step_cost(c: &mut Criterion) {
    let mut group = c.benchmark_group("step_cost_constant_density");
    group.sample_size(10);
    for agents in [100u32, 1_000, 10_000] {
        let cfg = scaled_config(agents);
        let types = group_type("Q").expect("Q exists").assign(agents);
        group.throughput(Throughput::Elements(
            u64::from(agents) * u64::from(ITERATIONS),
        ));
        group.bench_function(BenchmarkId::from_parameter(agents), |b| {
            b.iter_batched(
                || {
                    let sim = Simulation::new(&cfg, 7, 1, 0, 0, 9);
                    (sim, Heuristic::new(&cfg, &types))
                },
                |(mut sim, mut h)| {
                    sim.run(&mut h, ITERATIONS);
                    sim.rrvg()
                },
                BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

fn random_team(seed: u64) -> Vec<Network> {
    let mut rng = rng_for(seed, 0, 0, 0);
    (0..100)
        .map(|_| {
            let neurons: Vec<_> = (0..HIDDEN).map(|_| random_neuron(&mut rng, 10.0)).collect();
            Network::from_neurons(&neurons)
        })
        .collect()
}

/// An evolution epoch (1000 iterations, 100 neural agents, no recording) at a fixed FOV.
fn neural_epoch(c: &mut Criterion) {
    let mut group = c.benchmark_group("neural_epoch_1000_iterations");
    group.sample_size(10);
    group.throughput(Throughput::Elements(100 * 1000));
    let cfg = Config::default();
    for fov in [1u32, 9, 25, 49] {
        group.bench_function(BenchmarkId::new("fov", fov), |b| {
            b.iter_batched(
                || {
                    (
                        Simulation::new(&cfg, 7, 1, 0, 0, fov),
                        NeuralTeam::new(random_team(3)).with_fixed_fov(),
                    )
                },
                |(mut sim, mut team)| {
                    sim.run(&mut team, 1000);
                    sim.rrvg()
                },
                BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

/// The forward pass alone, per FOV (inputs 5 + FOV).
fn forward_pass(c: &mut Criterion) {
    let mut group = c.benchmark_group("forward_pass");
    let team = random_team(5);
    let mut rng = rng_for(6, 0, 0, 0);
    let inputs: Vec<f32> = (0..INPUTS)
        .map(|_| f32::from(u8::from(rand::RngExt::random_bool(&mut rng, 0.3))))
        .collect();
    group.throughput(Throughput::Elements(100));
    for fov in [1usize, 9, 25, 49] {
        let x = &inputs[..5 + fov];
        group.bench_function(BenchmarkId::new("fov", fov), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for net in &team {
                    acc += net.forward(std::hint::black_box(x))[0];
                }
                acc
            });
        });
        // What a simulation step calls: the same inputs as non-visual values and the
        // positions of the visual ones that are 1.
        let non_visual: [f32; 5] = std::array::from_fn(|k| inputs[k]);
        let valued: Vec<u8> = (0..fov as u8)
            .filter(|&k| inputs[5 + usize::from(k)] > 0.5)
            .collect();
        group.bench_function(BenchmarkId::new("sparse_fov", fov), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for net in &team {
                    acc += net.forward_sparse(&non_visual, std::hint::black_box(&valued))[0];
                }
                acc
            });
        });
    }
    group.finish();
}

/// One world: 40 000 base cells, a Gaussian-mixture weight (4 `exp`) and a key (`ln`) each,
/// then the 10 000 largest keys. Every epoch generates one.
fn world_generation(c: &mut Criterion) {
    let mut group = c.benchmark_group("world_generation");
    let cfg = Config::default();
    group.throughput(Throughput::Elements(
        u64::from(cfg.world.size_voxels).pow(2),
    ));
    for structure in [0u32, 9] {
        group.bench_function(BenchmarkId::new("structure", structure), |b| {
            b.iter(|| {
                let mut rng = rng_for(1, 0, 0, stream::WORLD);
                World::generate(&cfg.world, structure, &mut rng)
                    .rocks()
                    .len()
            });
        });
    }
    group.finish();
}

/// A conventional NE run of the quick preset's shape cut to 3 generations (10 epochs of 500
/// iterations, the random team's and generation 0's tests of 2 500, the final test),
/// recorded at `summary`, its epochs on 1 and 2 threads: the ratio of the two is what
/// `--threads 2` buys (BENCHMARKS.md, "Epochs in parallel").
fn ne_run_threads(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("ne_run_threads");
    group.sample_size(10);
    let mut config = Config::default();
    redrock_sim::presets::Preset::Quick.apply(&mut config);
    config.evolution.generations = 3;
    for threads in [1usize, 2] {
        let run = NeRun {
            config: config.clone(),
            method: NeMethod::Conventional,
            structure: 5,
            seed: 3,
            record: RecordLevel::Summary,
            frame_stride: 1,
            frame_generations: None,
        };
        let n = std::num::NonZeroUsize::new(threads).expect("1 or 2");
        group.throughput(Throughput::Elements(run.total_work()));
        let out = dir.path().join(format!("t{threads}.mcap"));
        group.bench_function(BenchmarkId::new("threads", threads), |b| {
            b.iter(|| {
                run.execute(&out, None, n, &mut |_, _| {})
                    .expect("run records")
            });
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    ne_run_threads,
    recorded_run,
    step_cost,
    neural_epoch,
    forward_pass,
    world_generation
);
criterion_main!(benches);
