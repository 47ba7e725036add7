//! Helpers shared by the end-to-end tests: run the real `redrock` binary.

#![allow(dead_code)]

pub mod rrd;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The umbrella binary built by cargo for these tests, or the one `REDROCK_TEST_BIN` names
/// (to run the same tests against a release build).
pub fn redrock() -> Command {
    match std::env::var_os("REDROCK_TEST_BIN") {
        Some(bin) => Command::new(bin),
        None => Command::new(env!("CARGO_BIN_EXE_redrock")),
    }
}

/// Starts `redrock <args>` with its output discarded and kills it once `ready()` holds
/// (polled every `poll`). `None` when the run ended first, which it must do successfully: on a
/// busy machine the test thread can lose the CPU for longer than the rest of a run takes.
/// Otherwise the status of the killed process.
pub fn kill_when<I, S>(
    args: I,
    poll: std::time::Duration,
    mut ready: impl FnMut() -> bool,
) -> Option<std::process::ExitStatus>
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let mut child = redrock()
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("redrock starts");
    let started = std::time::Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().expect("the run's status") {
            assert!(status.success(), "the run failed on its own: {status}");
            return None;
        }
        assert!(
            started.elapsed() < std::time::Duration::from_mins(2),
            "no progress"
        );
        std::thread::sleep(poll);
    }
    child.kill().expect("the run is killed");
    Some(child.wait().expect("the run's status"))
}

/// How many checkpoints the MCAP file at `path` holds as far as it can be read (0 when it
/// cannot be opened yet): the reader reads a file that is still being written.
pub fn checkpoints_in(path: &Path) -> usize {
    use redrock_schemas::{Record, RunReader, TopicSet};
    RunReader::open(path, TopicSet::ALL).map_or(0, |r| {
        r.filter(|m| matches!(m, Ok(m) if matches!(m.record, Record::Checkpoint(_))))
            .count()
    })
}

/// Starts `redrock <args()>`, which writes `killed`, and kills it once two checkpoints are in
/// its `.partial` file, up to five times. A kill that arrives after the run has written its
/// last byte interrupts nothing: the file, under either name, must then be the uninterrupted
/// run's `whole_bytes`, and it is deleted and the run starts again. Returns with the killed
/// run's `.partial` file on disk, to resume; fails if every run finished before its kill.
pub fn kill_after_two_checkpoints<I, S>(args: impl Fn() -> I, killed: &Path, whole_bytes: &[u8])
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let partial = redrock_schemas::partial_path(killed);
    let attempts = 5;
    let killed_mid_run = (0..attempts).any(|_| {
        let status = kill_when(args(), std::time::Duration::from_millis(10), || {
            checkpoints_in(&partial) >= 2
        });
        let left = if killed.exists() {
            assert!(!partial.exists(), "both names exist");
            killed
        } else {
            assert!(status.is_some(), "the run exited 0 without its output");
            &partial
        };
        if std::fs::read(left).unwrap() == whole_bytes {
            std::fs::remove_file(left).unwrap();
            return false;
        }
        assert!(!killed.exists(), "a killed run never looks complete");
        true
    });
    assert!(
        killed_mid_run,
        "the run finished before each of {attempts} kills"
    );
}

/// Runs `redrock replay <args>` and returns its output.
pub fn replay(args: &[&str]) -> Output {
    redrock()
        .arg("replay")
        .args(args)
        .output()
        .expect("redrock runs")
}

/// Runs `redrock analyze <args>` and returns its output.
pub fn analyze(args: &[&str]) -> Output {
    redrock()
        .arg("analyze")
        .args(args)
        .output()
        .expect("redrock runs")
}

/// A TCP port on 127.0.0.1 that was free a moment ago (bound and released: another process
/// may take it meanwhile, so callers try again on a new one).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `redrock replay RUN --spawn --port PORT`, to be given its `PATH` and run.
pub fn replay_spawning(run: &Path, port: u16) -> Command {
    let mut c = redrock();
    c.args(["replay", s(run), "--spawn", "--port", &port.to_string()]);
    c
}

/// Runs `redrock sim <args>` and returns its output.
pub fn sim(args: &[&str]) -> Output {
    redrock()
        .arg("sim")
        .args(args)
        .output()
        .expect("redrock runs")
}

/// Asserts that a process exited with `code`, showing its stderr when not.
pub fn expect_code(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Runs `redrock sim WORDS ARGS...`: `words` holds the fixed arguments, split on white
/// space, and `args` follow as given (paths, computed values), in that order.
pub fn sim_with(words: &str, args: &[&str]) -> Output {
    let mut v: Vec<&str> = words.split_whitespace().collect();
    v.extend_from_slice(args);
    sim(&v)
}

/// Records one run: `redrock sim run WORDS ARGS... --out DIR/NAME.mcap` (`words` split on
/// white space), which must succeed; returns the file.
pub fn record(dir: &Path, name: &str, words: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(format!("{name}.mcap"));
    let mut v: Vec<&str> = std::iter::once("run")
        .chain(words.split_whitespace())
        .collect();
    v.extend_from_slice(args);
    v.extend(["--out", s(&out)]);
    let o = sim(&v);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Runs `redrock sim experiment --preset PRESET --out OUT WORDS... EXTRA...`, `preset_words`
/// being the preset and then further arguments, split on white space.
pub fn experiment(preset_words: &str, out: &Path, extra: &[&str]) -> Output {
    let mut words = preset_words.split_whitespace();
    let preset = words.next().expect("a preset");
    let mut args = vec!["experiment", "--preset", preset, "--out", s(out)];
    args.extend(words);
    args.extend_from_slice(extra);
    sim(&args)
}

/// `run` arguments for a short heuristic run writing `out`.
pub fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        "--method",
        "heuristic",
        "--group",
        "Q",
        "--structure",
        "7",
        "--seed",
        "1",
        "--out",
        out,
    ];
    v.extend_from_slice(extra);
    v
}

/// `run` arguments for a short conventional NE run of `generations` generations (summaries
/// only) writing `out`.
pub fn conventional_run_args<'a>(out: &'a str, generations: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "--method",
        "conventional",
        "--structure",
        "6",
        "--seed",
        "4",
        "--preset",
        "smoke",
        "--generations",
        generations,
        "--record",
        "summary",
        "--out",
        out,
    ]
}

/// `configs/uncalibrated.toml`: the defaults before the calibration (docs/calibration.md),
/// for tests of mechanics written for those settings (a saturated task, the lander at the
/// centre of the base, FOV 9).
pub const UNCALIBRATED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/uncalibrated.toml");

/// `configs/calibrated-1.toml`: the first calibration's defaults, the defaults until issue 40
/// (14 142 valued rocks, the algorithm reading, false positives, every altitude, heuristic FOV
/// 1, no burst mutation), for tests of mechanics written for those settings.
pub const CALIBRATED_1: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/calibrated-1.toml");

/// The arguments of a small world that a heuristic run of group U at structure 5 uses up
/// (90% of its valued rocks evaluated, seeds 1 to 3): 300 valued rocks, a heuristic FOV of 49
/// voxels, the lander at the centre of the base, and the first calibration's sensor, which
/// sees from every altitude.
pub const USED_UP_WORLD: [&str; 8] = [
    "--set",
    "world.valued_rocks=300",
    "--set",
    "heuristic.fov_voxels=49",
    "--set",
    "world.lander_voxels=[100,100,0]",
    "--config",
    CALIBRATED_1,
];

/// Path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// A fresh temp dir.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Every file in `dir`.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// A short heuristic run recorded with `--record summary` (no frames) as `dir/s.mcap`.
pub fn summary_only_run(dir: &Path) -> PathBuf {
    let summary = dir.join("s.mcap");
    let o = sim(&run_args(
        s(&summary),
        &["--iterations", "50", "--record", "summary"],
    ));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    summary
}

/// Writes to `dst` the MCAP file `bytes` cut three quarters into its largest chunk, the
/// frames' (the /run header and the world are chunks of their own), as a killed run leaves
/// it: the reader streams the chunk's first zstd blocks.
pub fn cut_in_frames(bytes: &[u8], dst: &Path) {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let frames_chunk = summary
        .chunk_indexes
        .iter()
        .max_by_key(|c| c.uncompressed_size)
        .unwrap();
    let at = frames_chunk.chunk_start_offset + frames_chunk.chunk_length * 3 / 4;
    std::fs::write(dst, &bytes[..usize::try_from(at).unwrap()]).unwrap();
}

/// Copies the MCAP file `src` to `dst` message by message with `mcap::Writer` (zstd chunks,
/// the same channels and schemas), replacing the payload of the `index`-th message on
/// `topic` with bytes that are no protobuf message: a file that is well-formed MCAP but
/// damaged in the middle, as a bad disk or a buggy writer would leave it.
pub fn with_bad_message(src: &Path, dst: &Path, topic: &str, index: usize) {
    // Field 1 with wire type 7: no protobuf decoder accepts it.
    rewrite(src, dst, topic, index, Some(&[0x0f, 0xff, 0xff, 0xff]));
}

/// As [`with_bad_message`], but leaves the message out: a well-formed file missing a record.
pub fn without_message(src: &Path, dst: &Path, topic: &str, index: usize) {
    rewrite(src, dst, topic, index, None);
}

fn rewrite(src: &Path, dst: &Path, topic: &str, index: usize, payload: Option<&[u8]>) {
    let bytes = std::fs::read(src).expect("source file");
    let out = std::io::BufWriter::new(std::fs::File::create(dst).expect("destination"));
    let mut writer = mcap::WriteOptions::new()
        .profile("redrock")
        .compression(Some(mcap::Compression::Zstd))
        .create(out)
        .expect("writer");
    let mut seen = 0;
    for msg in mcap::MessageStream::new(&bytes).expect("an MCAP source") {
        let mut msg = msg.expect("the source decodes");
        if msg.channel.topic == topic {
            seen += 1;
            if seen - 1 == index {
                match payload {
                    Some(p) => msg.data = std::borrow::Cow::Owned(p.to_vec()),
                    None => continue,
                }
            }
        }
        writer.write(&msg).expect("writes");
    }
    assert!(
        seen > index,
        "{} has only {seen} {topic} messages",
        src.display()
    );
    writer.finish().expect("finishes");
}

/// A `/run` header that passes the validation step: a heuristic run of `agents` explorers
/// in a 10^3 world, recorded with frames at stride 1, of `iterations` iterations.
pub fn valid_run_info(agents: u32, iterations: u32) -> redrock_schemas::proto::RunInfo {
    use redrock_schemas::proto;
    proto::RunInfo {
        schema_version: Some(redrock_schemas::SCHEMA_VERSION),
        method: proto::Method::Heuristic as i32,
        group_type: "Q".to_owned(),
        record_level: proto::RecordLevel::Frames as i32,
        frame_stride: 1,
        agent_count: agents,
        world_size_voxels: 10,
        iterations_per_epoch: iterations,
        log_time_nanos_per_iteration: redrock_schemas::LOG_TIME_NANOS_PER_ITERATION,
        ..Default::default()
    }
}

/// The `/world` of the test simulation of [`valid_run_info`], starting at global iteration 0
/// (no valued rocks).
pub fn valid_world() -> redrock_schemas::proto::World {
    redrock_schemas::proto::World {
        test: true,
        size_voxels: 10,
        rock_count: 100,
        ..Default::default()
    }
}

/// Copies the run `src` to `dst` message by message with the typed writer (`RunWriter`, on
/// `mcap::Writer`), letting `edit` change the `index`-th message on `topic` (or drop it, by
/// returning false): a well-formed file with one hostile value.
pub fn with_edited_message(
    src: &Path,
    dst: &Path,
    topic: &str,
    index: usize,
    edit: impl FnOnce(&mut redrock_schemas::Record) -> bool,
) {
    use redrock_schemas::{RunReader, RunWriter, TopicSet};
    let mut edit = Some(edit);
    let mut seen = 0;
    let mut w = RunWriter::create(dst).expect("destination");
    for m in RunReader::open(src, TopicSet::ALL).expect("a run") {
        let mut m = m.expect("the source reads");
        if m.topic() == topic {
            seen += 1;
            if seen - 1 == index && !(edit.take().expect("once"))(&mut m.record) {
                continue;
            }
        }
        w.copy(&m).expect("writes");
    }
    assert!(
        seen > index,
        "{} has only {seen} {topic} messages",
        src.display()
    );
    w.finish().expect("finishes");
}

/// A run's test RRVG (from its `/epochs`) and its test world's valued rocks (the cells its
/// `/world` lists), read with the schemas' reader, not the analyzer.
pub fn test_rrvg_and_supply(path: &Path) -> (f64, f64) {
    use redrock_schemas::{Record, RunReader, TopicSet};
    let filter = TopicSet {
        world: true,
        epochs: true,
        ..TopicSet::NONE
    };
    let (mut rrvg, mut valued) = (None, None);
    for m in RunReader::open(path, filter).unwrap() {
        match m.unwrap().record {
            Record::World(w) if w.test => {
                assert!(
                    !w.valued_rocks_omitted,
                    "{}: the test world lists its rocks",
                    path.display()
                );
                valued = Some(w.valued_rock_cells.len() as f64);
            }
            Record::Epoch(e) if e.test => rrvg = Some(f64::from(e.rrvg)),
            _ => {}
        }
    }
    (rrvg.unwrap(), valued.unwrap())
}

/// The distinct valued rocks a run's test simulation evaluated, from its agents'
/// `rocks_evaluated` in `/epochs` (each counts a valued rock at its first evaluation), read
/// with the schemas' reader: a second source beside the recorded `exhaustion`.
pub fn test_evaluated(path: &Path) -> f64 {
    use redrock_schemas::{Record, RunReader, TopicSet};
    let filter = TopicSet {
        epochs: true,
        ..TopicSet::NONE
    };
    RunReader::open(path, filter)
        .unwrap()
        .find_map(|m| match m.unwrap().record {
            Record::Epoch(e) if e.test => {
                Some(e.rocks_evaluated.iter().map(|&x| f64::from(x)).sum())
            }
            _ => None,
        })
        .expect("a test simulation")
}
