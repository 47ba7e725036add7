//! `redrock replay --spawn` starts the rerun viewer bound to loopback unless `--bind` says
//! otherwise. Everywhere: a stand-in `rerun` on PATH records the arguments it was started
//! with. With the real viewer (ignored by `cargo test`, run by `.ci/run`, which installs
//! rerun-sdk, as `cargo test --test replay_viewer -- --ignored`): the listening socket is
//! read from the kernel's table (`/proc/net/tcp`, `/proc/net/tcp6`), not from anything
//! redrock or rerun prints.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{s, tmp};

/// A short run with frames, for replays whose viewer is the point.
const QUICK_RUN: &str = "--group Q --structure 7 --seed 1 --iterations 40 --record frames";

/// The real `rerun` on PATH (CI installs rerun-sdk before the tests).
fn real_rerun() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("rerun"))
        .find(|p| p.is_file())
}

/// Ends the viewer's whole process group when dropped, also when an assertion fails:
/// the spawned viewer is detached (its own session), so nothing else would end it.
struct ViewerGroup {
    pid_file: PathBuf,
}

impl ViewerGroup {
    fn pid(&self) -> Option<String> {
        std::fs::read_to_string(&self.pid_file)
            .ok()
            .map(|p| p.trim().to_owned())
            .filter(|p| !p.is_empty())
    }
}

impl Drop for ViewerGroup {
    fn drop(&mut self) {
        if let Some(pid) = self.pid() {
            let group = format!("-{pid}");
            let _ = Command::new("kill").args(["-TERM", "--", &group]).status();
            // Give it a moment, then make sure.
            for _ in 0..50 {
                let alive = Command::new("kill")
                    .args(["-0", "--", &group])
                    .stderr(std::process::Stdio::null())
                    .status()
                    .is_ok_and(|st| st.success());
                if !alive {
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
            let _ = Command::new("kill").args(["-KILL", "--", &group]).status();
        }
    }
}

/// A `rerun` on a PATH of its own that runs the real one and writes its process id (which
/// stays the process group's id: `re_sdk` makes a detached viewer its own session leader).
///
/// Its output goes to a log file: a viewer that kept the replay's stderr open would keep
/// the test waiting for it. It adds `--serve-grpc`: the viewer's gRPC server alone, bound by the same `--bind` and
/// `--port` that redrock passes. A windowed viewer needs a display, and `rerun --headless`
/// needs a render context that a machine without a GPU lacks (it panics with "Failed to get
/// render context" here, after it has started listening).
fn wrapped_rerun(dir: &Path, real: &Path) -> (PathBuf, ViewerGroup) {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let pid_file = dir.join("viewer.pid");
    let script = format!(
        "#!/bin/sh\ncase \"$1\" in --version) exec '{real}' \"$@\";; esac\n\
         echo $$ > '{pid}'\nexec '{real}' \"$@\" --serve-grpc >'{log}' 2>&1\n",
        real = real.display(),
        pid = pid_file.display(),
        log = dir.join("viewer.log").display(),
    );
    let wrapper = bin.join("rerun");
    std::fs::write(&wrapper, script).unwrap();
    let mut perms = std::fs::metadata(&wrapper).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&wrapper, perms).unwrap();
    (bin, ViewerGroup { pid_file })
}

/// The local addresses (kernel hex, e.g. `0100007F`) of every socket listening on `port`.
fn listening_on(port: u16) -> Vec<String> {
    let port_hex = format!("{port:04X}");
    let mut out = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let Ok(text) = std::fs::read_to_string(table) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let fields: Vec<&str> = line.split_whitespace().collect();
            // sl, local_address, rem_address, st (0A = LISTEN), ...
            if fields.len() > 3
                && fields[3] == "0A"
                && let Some((addr, p)) = fields[1].split_once(':')
                && p == port_hex
            {
                out.push(addr.to_owned());
            }
        }
    }
    out
}

/// Replays `mcap` into a viewer spawned with `bind_args`; returns the replay's stderr and
/// the listening addresses seen while the viewer runs. The viewer is ended before return.
fn spawn_and_look(
    dir: &Path,
    real: &Path,
    mcap: &Path,
    bind_args: &[&str],
) -> (String, Vec<String>) {
    let (bin, viewer) = wrapped_rerun(dir, real);
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // The free port is found by binding and releasing it, so another process may take it
    // before the viewer does (redrock would then reuse that listener, and the wrapper starts
    // no viewer): try again on a new port, a few times.
    let mut attempt = 0;
    let (port, out) = loop {
        attempt += 1;
        let _ = std::fs::remove_file(&viewer.pid_file);
        let port = common::free_port();
        let out = common::replay_spawning(mcap, port)
            .args(bind_args)
            .env("PATH", &path)
            .output()
            .expect("redrock runs");
        if viewer.pid().is_some() || attempt == 3 {
            break (port, out);
        }
    };
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "replay --spawn {bind_args:?}: {:?}\n{stderr}",
        out.status
    );
    assert!(
        viewer.pid().is_some(),
        "the wrapper started a viewer: {stderr}"
    );
    let addrs = listening_on(port);
    drop(viewer);
    (stderr, addrs)
}

/// A stand-in `rerun` that writes the arguments it was started with to `args` and exits
/// with `status` without listening: redrock then reports that the viewer did not start
/// (exit 1: at once for a failure, after its 15 s wait for a launcher that exited 0, which
/// may have forked a viewer still starting), and the arguments say what it asked of the
/// viewer.
fn stand_in(dir: &Path, status: u8) -> PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let script = format!(
        "#!/bin/sh
case \"$1\" in --version) echo 'rerun-cli 0.36.3'; exit 0;; esac
\
         for a in \"$@\"; do echo \"$a\"; done > '{}'\nexit {status}\n",
        dir.join("args").display()
    );
    let path = bin.join("rerun");
    std::fs::write(&path, script).unwrap();
    let mut perms = std::fs::metadata(&path).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&path, perms).unwrap();
    bin
}

/// Runs everywhere: the viewer is asked to bind 127.0.0.1 by default, and the given address
/// with `--bind` (the two replays run side by side, each with its own stand-in). The first
/// stand-in fails (exit 5), the second exits 0 and never listens: both are reported.
#[test]
fn the_viewer_is_asked_to_bind_loopback_by_default() {
    let dir = tmp();
    let mcap = common::record(dir.path(), "q", QUICK_RUN, &[]);
    let cases = [
        ("default", &[][..], 5),
        ("any", &["--bind", "0.0.0.0"][..], 0),
    ];
    let runs: Vec<_> = cases
        .iter()
        .map(|(name, bind, status)| {
            let case = dir.path().join(name);
            std::fs::create_dir_all(&case).unwrap();
            let bin = stand_in(&case, *status);
            let path = format!(
                "{}:{}",
                bin.display(),
                std::env::var("PATH").unwrap_or_default()
            );
            let child = common::replay_spawning(&mcap, common::free_port())
                .args(*bind)
                .env("PATH", &path)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            (case, child)
        })
        .collect();
    for ((case, child), (name, _, status)) in runs.into_iter().zip(cases) {
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        let said = if status == 0 {
            "did not start listening".to_owned()
        } else {
            format!("exited with status {status} before it listened")
        };
        assert!(stderr.contains(&said), "{name}: {stderr}");
        let args = std::fs::read_to_string(case.join("args")).expect("the stand-in ran");
        let args: Vec<&str> = args.lines().collect();
        let want = if name == "default" {
            "--bind=127.0.0.1"
        } else {
            "--bind=0.0.0.0"
        };
        assert!(args.contains(&want), "{name}: {args:?}");
        assert!(args.iter().any(|a| a.starts_with("--port=")), "{args:?}");
    }
}

#[test]
#[ignore = "needs the real rerun viewer on PATH (pip install rerun-sdk==0.36.3); .ci/run installs it and runs this with --ignored"]
fn spawned_viewer_listens_on_loopback_unless_bound_elsewhere() {
    let real = real_rerun().expect("`rerun` on PATH: pip install rerun-sdk==0.36.3");
    let dir = tmp();
    let mcap = common::record(dir.path(), "q", QUICK_RUN, &[]);

    // The default: loopback only, and nothing said about the network.
    let (stderr, addrs) = spawn_and_look(dir.path(), &real, &mcap, &[]);
    assert!(!addrs.is_empty(), "the viewer listened: {stderr}");
    assert!(
        addrs.iter().all(|a| a == "0100007F"),
        "every listening socket is 127.0.0.1: {addrs:?}"
    );
    assert!(!stderr.contains("reachable from the network"), "{stderr}");

    // Every interface, when asked, with a warning.
    let (stderr, addrs) = spawn_and_look(dir.path(), &real, &mcap, &["--bind", "0.0.0.0"]);
    assert!(
        addrs.iter().any(|a| a == "00000000"),
        "--bind 0.0.0.0 listens on every interface: {addrs:?}"
    );
    assert!(
        stderr.contains("reachable from the network") && stderr.contains("0.0.0.0:"),
        "{stderr}"
    );

    // Something already on the port would be reused with its own bind: refused with
    // another --bind, before any viewer starts.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let o = common::redrock()
        .args([
            "replay",
            s(&mcap),
            "--spawn",
            "--port",
            &port,
            "--bind",
            "0.0.0.0",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already listens on port"));
    drop(taken);

    // An address that is not one is a usage error.
    let o = common::redrock()
        .args(["replay", s(&mcap), "--spawn", "--bind", "localhost-ish"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--bind"));
}
