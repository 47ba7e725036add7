//! One replay, the library call behind `redrock replay`: read the catalog, select the epoch,
//! stream its frames and events into a rerun recording (a file, a spawned viewer or a
//! running one). The command parses flags into a [`Request`]; the quickstart builds one.

use std::fmt::Write as _;
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use redrock_schemas::{RunSource, proto};

use crate::catalog::{Catalog, EpochEntry, Selection};
pub use crate::epoch::{EpochRecord, Streamed, read_epoch};
use crate::error::{PartialError, UsageError};
use crate::scene::{Logged, Scene, SceneOptions};

/// The rerun version this build writes; `pip install rerun-sdk==` this gives the viewer.
pub const RERUN_VERSION: &str = "0.36.3";

/// What to replay and where to.
#[derive(Debug, Clone)]
pub struct Request {
    /// The run file (`.mcap`, or a killed run's `.mcap.partial`).
    pub file: PathBuf,
    /// Which epoch.
    pub selection: Selection,
    /// Iterations to replay (all of the epoch's when `None`).
    pub iterations: Option<IterRange>,
    /// Log every N-th recorded frame (at least 1).
    pub stride: u32,
    /// Also draw each agent's field-of-view footprint on the base.
    pub fov: bool,
    /// Where the recording goes.
    pub target: Target,
}

/// Where a replay's recording goes.
#[derive(Debug, Clone)]
pub enum Target {
    /// An `.rrd` file (default: [`default_output`] of the input).
    File(Option<PathBuf>),
    /// A `rerun` viewer started from PATH, listening on `bind:port` (one already listening
    /// there is reused, as rerun does).
    Spawn {
        /// Its port.
        port: u16,
        /// The address it listens on.
        bind: IpAddr,
    },
    /// A running viewer, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
    /// A Foxglove MCAP file of Foxglove's well-known schemas (`crate::foxglove`).
    Foxglove(PathBuf),
}

/// An iteration range `A..B` (either end optional).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IterRange {
    /// First iteration.
    pub start: Option<u32>,
    /// One past the last iteration.
    pub end: Option<u32>,
}

/// The default output: the input's name with `.rrd` (`run.mcap`, `run.mcap.partial` ->
/// `run.rrd`).
#[must_use]
pub fn default_output(input: &Path) -> PathBuf {
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(".partial")
        .unwrap_or(&name)
        .strip_suffix(".mcap")
        .unwrap_or_else(|| name.strip_suffix(".partial").unwrap_or(&name))
        .to_owned();
    input.with_file_name(format!("{stem}.rrd"))
}

/// Where the recording goes.
enum Sink {
    File { out: PathBuf, partial: PathBuf },
    Spawn { port: u16, bind: IpAddr },
    Connect(String),
}

/// Removes a half-written `.rrd.partial` when the replay fails: no file left behind.
struct RemoveOnDrop(Option<PathBuf>);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        if let Some(path) = self.0.take() {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Refuses `--connect` to an address where nothing listens: rerun's client would retry
/// forever in the background.
fn check_listening(url: &str) -> Result<(), UsageError> {
    use std::net::ToSocketAddrs as _;
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let authority = rest.split('/').next().unwrap_or_default();
    let bad = |why: String| {
        UsageError(format!(
            "--connect {url}: {why}; start a viewer with `rerun` (pip install \
             rerun-sdk=={RERUN_VERSION}), or use --spawn"
        ))
    };
    let addr = authority
        .to_socket_addrs()
        .map_err(|e| bad(format!("`{authority}` is not a host:port ({e})")))?
        .next()
        .ok_or_else(|| bad(format!("`{authority}` resolves to no address")))?;
    std::net::TcpStream::connect_timeout(&addr, std::time::Duration::from_secs(3))
        .map(drop)
        .map_err(|e| bad(format!("no viewer is listening at {addr} ({e})")))
}

fn which(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

/// What a replay did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The `.rrd` written, if any.
    pub out: Option<PathBuf>,
    /// What was logged.
    pub logged: Logged,
    /// What was lost, one line each: the input ended early, or messages were left out as
    /// invalid. Empty for a whole, valid file.
    pub warnings: Vec<String>,
}

/// Logs epoch `entry` of `catalog` (read from `source`) into `rec`: its static world, then
/// its frames and events of iterations `first..end` (see [`read_epoch`]). `progress` is
/// called with each frame's iteration.
pub fn log_epoch(
    rec: &rerun::RecordingStream,
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &RunSource,
    (first, end): (u32, u32),
    options: SceneOptions,
    progress: &mut dyn FnMut(u32),
) -> anyhow::Result<Streamed> {
    crate::scene::log_description(rec, markdown(catalog, entry, (first, end)))?;
    crate::scene::log_generations(rec, &catalog.generations)?;
    let mut scene = Scene::new(
        rec,
        &catalog.run,
        &entry.world,
        entry.summary.as_ref(),
        first,
        options,
    )?;
    let (lost, integrity) = read_epoch(catalog, entry, source, end, &mut |record| {
        match record {
            EpochRecord::Frame(f) => {
                scene.push_frame(f)?;
                progress(f.iteration);
            }
            EpochRecord::Event(e) => scene.push_event(e),
        }
        Ok(())
    })?;
    let logged = scene.finish()?;
    Ok(Streamed {
        logged,
        lost,
        integrity,
    })
}

fn markdown(catalog: &Catalog, entry: &EpochEntry, range: (u32, u32)) -> String {
    let run = &catalog.run;
    let method = match run.method() {
        proto::Method::Heuristic => format!("heuristic, group type {}", run.group_type),
        proto::Method::Conventional => "conventional neuro-evolution".to_owned(),
        proto::Method::Cone => "CONE (collective neuro-evolution)".to_owned(),
        proto::Method::RandomSearch => "random search (the neuro-evolution baseline)".to_owned(),
        proto::Method::Unspecified => "unknown method".to_owned(),
    };
    let mut md = format!(
        "# {}\n\n- method: {method}\n- degree of structure: {}\n- seed: {}\n- agents: {}\n\
         - replayed: {}, iterations {}..{}\n",
        catalog.path.display(),
        run.structure,
        run.seed,
        run.agent_count,
        entry.name(),
        range.0,
        range.1,
    );
    if let Some(s) = &entry.summary {
        let mut counts = std::collections::BTreeMap::new();
        for a in 0..s.iterations_detect.len() {
            *counts.entry(crate::display::role_of(s, a)).or_insert(0u32) += 1;
        }
        let roles: Vec<String> = counts.iter().map(|(r, n)| format!("{n} {r}")).collect();
        let _ = write!(
            md,
            "- RRVG of this epoch: {}
- roles (> 50% of lifetime): {}
",
            s.rrvg,
            roles.join(", ")
        );
    }
    md.push_str(
        "\nColours: agents by activity, rocks red (valued), yellow (evaluated), green \
         (delivered); white lines are delivery chains (evaluator, relays, deliverer, lander).\n",
    );
    md
}

/// Carries out `request`; the library entry point behind the binary.
///
/// # Errors
/// [`UsageError`] for an unreadable input, a selection or range it does not hold, or an
/// output that cannot be written; [`PartialError`] when what was lost is why the selection
/// is missing; the rerun SDK's errors otherwise.
pub fn replay(request: &Request) -> anyhow::Result<Outcome> {
    let args = request;
    let source = RunSource::from(&args.file);
    let catalog = Catalog::read(&source)?;
    let entry = match catalog.select(args.selection) {
        Ok(entry) => entry.clone(),
        // What was lost may be why the selection is missing: say it with the error.
        Err(e) if !catalog.warnings().is_empty() => {
            return Err(PartialError {
                warnings: catalog.warnings(),
                message: e.to_string(),
            }
            .into());
        }
        Err(e) => return Err(e.into()),
    };
    let total = entry.iterations(&catalog.run);
    let range = args.iterations.unwrap_or(IterRange {
        start: None,
        end: None,
    });
    let first = range.start.unwrap_or(0);
    let end = range.end.unwrap_or(total).min(total);
    if first >= end {
        return Err(UsageError(format!(
            "--iterations: {} has iterations 0..{total}; {first}.. is past its end",
            entry.name()
        ))
        .into());
    }
    let options = SceneOptions {
        fov_footprint: args.fov,
        stride: args.stride,
    };
    if let Target::Foxglove(out) = &args.target {
        return replay_foxglove(&catalog, &entry, &source, (first, end), options, out);
    }
    let sink = if let Target::Spawn { port, bind } = args.target {
        if which("rerun").is_none() {
            return Err(UsageError(format!(
                "--spawn: no `rerun` viewer on PATH; install it with \
                 `pip install rerun-sdk=={RERUN_VERSION}`, or write a file with -o and open it later"
            ))
            .into());
        }
        Sink::Spawn { port, bind }
    } else if let Target::Connect(url) = &args.target {
        check_listening(url)?;
        Sink::Connect(url.clone())
    } else {
        let out = match &args.target {
            Target::File(Some(out)) => out.clone(),
            _ => default_output(&args.file),
        };
        let partial = redrock_schemas::partial_path(&out);
        Sink::File { out, partial }
    };
    // Declared before the recording so that it drops after it (the file is closed first).
    let mut cleanup = RemoveOnDrop(match &sink {
        Sink::File { partial, .. } => Some(partial.clone()),
        Sink::Spawn { .. } | Sink::Connect(_) => None,
    });
    let evolution = catalog.run.method() != proto::Method::Heuristic;
    let stem = args
        .file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let builder = rerun::RecordingStreamBuilder::new("redrock")
        // Deterministic id: replaying the same selection again replaces it in a viewer.
        .recording_id(format!(
            "{stem}:g{}:e{}:{}",
            entry.world.generation,
            entry.world.epoch,
            if entry.world.test { "test" } else { "epoch" }
        ))
        .with_blueprint(crate::blueprint::default_blueprint(evolution));
    let rec = match &sink {
        Sink::File { partial, out } => builder
            .save(partial)
            .map_err(|e| UsageError(format!("cannot write {}: {e}", out.display())))?,
        &Sink::Spawn { port, bind } => {
            let (opts, addr) = spawn_options(port, bind);
            // rerun reuses whatever listens on the port (it probes 127.0.0.1), so a viewer
            // already there would keep its own bind: refuse rather than say it is the one
            // asked for.
            let loopback = std::net::SocketAddr::new(std::net::Ipv4Addr::LOCALHOST.into(), port);
            if !bind.is_loopback()
                && std::net::TcpStream::connect_timeout(&loopback, Duration::from_millis(500))
                    .is_ok()
            {
                return Err(UsageError(format!(
                    "--bind {bind}: a viewer already listens on port {port} and would be reused \
                     with its own bind; close it, or choose another --port"
                ))
                .into());
            }
            if !bind.is_loopback() {
                eprintln!(
                    "warning: the viewer listens on {}: it is reachable from the network, and \
                     anyone who can reach that port can read this replay or log into the viewer",
                    std::net::SocketAddr::new(bind, port)
                );
            }
            // re_sdk's own `spawn_opts` would connect to 127.0.0.1 whatever the bind; connect
            // to the address the viewer listens on instead.
            let spawned = rerun::spawn(&opts)?;
            // The viewer may start and die at once (no display); rerun's client would then
            // retry forever, so wait for it to listen, and stop at once if the process we
            // started failed.
            let started = std::time::Instant::now();
            while std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(500)).is_err() {
                if let Some(status) = spawned.child_pid.and_then(failed_exit) {
                    anyhow::bail!(
                        "--spawn: the rerun viewer exited with status {status} before it listened \
                         on {addr} (is there a display?); write a file with -o and open it where \
                         there is one"
                    );
                }
                if started.elapsed() > Duration::from_secs(15) {
                    anyhow::bail!(
                        "--spawn: the rerun viewer did not start listening on {addr} within 15 s \
                         (is there a display?); write a file with -o and open it where there is one"
                    );
                }
                std::thread::sleep(Duration::from_millis(200));
            }
            builder.connect_grpc_opts(format!("rerun+http://{addr}/proxy"))?
        }
        Sink::Connect(url) => builder.connect_grpc_opts(url.clone())?,
    };
    rec.set_log_time_enabled(false);
    // With an explicit recording id the builder sends no properties; name it here.
    rec.send_recording_name(format!("{stem}: {}", entry.name()))?;
    let bar = progress(u64::from(end - first));
    let streamed = log_epoch(
        &rec,
        &catalog,
        &entry,
        &source,
        (first, end),
        options,
        &mut |iteration| bar.set_position(u64::from(iteration.saturating_sub(first))),
    )?;
    bar.finish_and_clear();
    rec.flush_with_timeout(crate::scene::SINK_FLUSH_TIMEOUT)?;
    drop(rec);
    let out = match sink {
        Sink::File { out, partial } => {
            std::fs::rename(&partial, &out)
                .map_err(|e| UsageError(format!("cannot write {}: {e}", out.display())))?;
            cleanup.0 = None;
            Some(out)
        }
        Sink::Spawn { .. } | Sink::Connect(_) => None,
    };
    Ok(outcome(&catalog, out, streamed))
}

/// What a replay did, with what the catalog and the epoch's pass lost.
fn outcome(catalog: &Catalog, out: Option<PathBuf>, streamed: Streamed) -> Outcome {
    let mut warnings = catalog.integrity.warnings(&catalog.path);
    warnings.extend(streamed.integrity.warnings(&catalog.path));
    // The catalog's pass reads the whole file; a cut it found stands for the frames' too.
    warnings.extend(catalog.lost.clone().or(streamed.lost));
    Outcome {
        out,
        logged: streamed.logged,
        warnings,
    }
}

/// `--foxglove OUT`: the epoch as a Foxglove MCAP file, written to `OUT.partial` and renamed
/// when whole (a failed replay leaves nothing behind).
fn replay_foxglove(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &RunSource,
    (first, end): (u32, u32),
    options: SceneOptions,
    out: &Path,
) -> anyhow::Result<Outcome> {
    // Writing over the input would lose the run: refuse it, whatever the spelling.
    let same = |a: &Path, b: &Path| matches!((a.canonicalize(), b.canonicalize()), (Ok(a), Ok(b)) if a == b);
    if same(out, &catalog.path) {
        return Err(UsageError(format!(
            "--foxglove {}: that is the run file being replayed; name another output",
            out.display()
        ))
        .into());
    }
    let partial = redrock_schemas::partial_path(out);
    let mut cleanup = RemoveOnDrop(Some(partial.clone()));
    let bar = progress(u64::from(end - first));
    let streamed = crate::foxglove::write_epoch(
        catalog,
        entry,
        source,
        (first, end),
        options,
        (&partial, out),
        &mut |iteration| bar.set_position(u64::from(iteration.saturating_sub(first))),
    )?;
    bar.finish_and_clear();
    std::fs::rename(&partial, out)
        .map_err(|e| UsageError(format!("cannot write {}: {e}", out.display())))?;
    cleanup.0 = None;
    Ok(outcome(catalog, Some(out.to_path_buf()), streamed))
}

/// The spawn options for a viewer on `port` bound to `bind`, and the address to reach it at.
///
/// `re_sdk` passes the viewer only `--port`, and rerun's `--bind` defaults to every interface
/// (`0.0.0.0`), so the bind is always passed, as an extra argument. An unspecified address
/// (`0.0.0.0`, `::`) listens on loopback too, which is where the stream then goes.
/// The exit status of the viewer process `pid` that `rerun::spawn` started, if it has
/// exited with a failure. rerun drops its handle on the child, so ask the kernel: a launcher
/// that forks the viewer and exits 0 is no failure (the viewer it forked may still bind).
#[cfg(unix)]
fn failed_exit(pid: u32) -> Option<i32> {
    let pid = rustix::process::Pid::from_raw(i32::try_from(pid).ok()?)?;
    let (_, status) = rustix::process::waitpid(Some(pid), rustix::process::WaitOptions::NOHANG)
        .ok()
        .flatten()?;
    match status.exit_status() {
        Some(0) => None,
        Some(code) => Some(code),
        // Killed by a signal: report the signal's shell-style status.
        None => status.terminating_signal().map(|s| 128 + s),
    }
}

#[cfg(not(unix))]
fn failed_exit(_pid: u32) -> Option<i32> {
    None
}

fn spawn_options(port: u16, bind: std::net::IpAddr) -> (rerun::SpawnOptions, std::net::SocketAddr) {
    let opts = rerun::SpawnOptions {
        port,
        extra_args: vec![format!("--bind={bind}")],
        ..rerun::SpawnOptions::default()
    };
    let reach = match bind {
        std::net::IpAddr::V4(ip) if ip.is_unspecified() => std::net::Ipv4Addr::LOCALHOST.into(),
        std::net::IpAddr::V6(ip) if ip.is_unspecified() => std::net::Ipv6Addr::LOCALHOST.into(),
        ip => ip,
    };
    (opts, std::net::SocketAddr::new(reach, port))
}

fn progress(len: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("replay [{bar:40}] {pos}/{len} iterations, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
