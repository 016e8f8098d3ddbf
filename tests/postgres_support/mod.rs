//! A throwaway PostgreSQL server for the tests, started by the harness itself: Debian's
//! `postgresql` binaries, `initdb` into a temporary folder and `pg_ctl start` on a free port of
//! 127.0.0.1 (as the unprivileged `postgres` user when the tests run as root, since the server
//! refuses root). One server per test binary, started on first use; each caller gets a database
//! of its own. A watchdog process stops the server and deletes its folder once the test binary
//! has exited, whether it passed, failed or was killed.
//!
//! Without the binaries the tests fail naming the package to install, unless
//! `FLEETPLAN_SKIP_POSTGRES_TESTS=1` is set (then [`database`] answers `None`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The running server of this test binary.
struct Cluster {
    bin: PathBuf,
    port: u16,
    /// Runs commands as the `postgres` user (when the tests run as root).
    as_user: Option<String>,
}

static CLUSTER: OnceLock<Option<Cluster>> = OnceLock::new();
static DATABASES: AtomicUsize = AtomicUsize::new(0);

/// Whether the PostgreSQL tests were asked to be skipped (`FLEETPLAN_SKIP_POSTGRES_TESTS=1`).
pub fn skipped() -> bool {
    std::env::var_os("FLEETPLAN_SKIP_POSTGRES_TESTS").is_some_and(|value| value == "1")
}

/// The URL of a new, empty database on this binary's server (started on first use), or `None`
/// when the tests are skipped.
pub fn database() -> Option<String> {
    let cluster = CLUSTER.get_or_init(start).as_ref()?;
    let name = format!(
        "t{}_{}",
        std::process::id(),
        DATABASES.fetch_add(1, Ordering::Relaxed)
    );
    let status = cluster
        .command("createdb")
        .args([
            "-h",
            "127.0.0.1",
            "-p",
            &cluster.port.to_string(),
            "-U",
            "postgres",
            &name,
        ])
        .stdout(Stdio::null())
        .status()
        .expect("createdb runs");
    assert!(status.success(), "createdb {name} failed");
    Some(format!("postgres://postgres@127.0.0.1:{}/{name}", cluster.port))
}

impl Cluster {
    /// `program` of the server's binaries, run as the `postgres` user when we are root.
    fn command(&self, program: &str) -> Command {
        command_as(self.as_user.as_deref(), &self.bin.join(program))
    }
}

/// `program` run as `user` (or ourselves), from `/`: the `postgres` user may not enter the
/// checkout's folder (a CI clone in a private temporary folder), and the server's tools fail in
/// a working folder they cannot read.
fn command_as(user: Option<&str>, program: &Path) -> Command {
    let mut command = match user {
        Some(user) => {
            let mut command = Command::new("runuser");
            command.args(["-u", user, "--"]).arg(program);
            command
        }
        None => Command::new(program),
    };
    command.current_dir("/");
    command
}

/// The folder of `initdb`, `pg_ctl` and `createdb`: found from the `PATH`, else Debian's newest
/// `/usr/lib/postgresql/<version>/bin`.
fn find_binaries() -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|path| std::env::split_paths(&path).collect())
        .unwrap_or_default();
    let mut debian: Vec<(u32, PathBuf)> = std::fs::read_dir("/usr/lib/postgresql")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let version = entry.file_name().to_str()?.parse().ok()?;
            Some((version, entry.path().join("bin")))
        })
        .collect();
    debian.sort();
    candidates.extend(debian.into_iter().rev().map(|(_, bin)| bin));
    // A link on the PATH (`/usr/local/bin/initdb -> /usr/lib/postgresql/15/bin/initdb`) leads to
    // the folder of all the server's binaries.
    candidates
        .into_iter()
        .filter_map(|bin| {
            Some(
                std::fs::canonicalize(bin.join("initdb"))
                    .ok()?
                    .parent()?
                    .to_path_buf(),
            )
        })
        .find(|bin| {
            ["pg_ctl", "createdb"]
                .iter()
                .all(|program| bin.join(program).is_file())
        })
}

fn output_of(command: &mut Command) -> String {
    let output = command.output().expect("the command runs");
    String::from_utf8_lossy(&output.stdout).trim().to_owned()
}

fn start() -> Option<Cluster> {
    if skipped() {
        eprintln!("FLEETPLAN_SKIP_POSTGRES_TESTS=1: PostgreSQL tests skipped");
        return None;
    }
    let bin = find_binaries().unwrap_or_else(|| {
        panic!(
            "the PostgreSQL tests need Debian's postgresql package (initdb, pg_ctl): \
             `apt-get install -y postgresql` (scripts/test installs it as root), or set \
             FLEETPLAN_SKIP_POSTGRES_TESTS=1 to skip them"
        )
    });
    let root = output_of(Command::new("id").arg("-u")) == "0";
    let as_user = root.then(|| "postgres".to_owned());
    let dir = std::env::temp_dir().join(format!("fleetplan-pg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("the server's folder");
    if let Some(user) = &as_user {
        let uid: u32 = output_of(Command::new("id").args(["-u", user]))
            .parse()
            .expect("the postgres user exists (installed with the postgresql package)");
        let gid: u32 = output_of(Command::new("id").args(["-g", user]))
            .parse()
            .expect("its group");
        std::os::unix::fs::chown(&dir, Some(uid), Some(gid)).expect("the folder given to postgres");
    }
    let data = dir.join("data");
    let initdb = command_as(as_user.as_deref(), &bin.join("initdb"))
        .arg("-D")
        .arg(&data)
        .args(["-U", "postgres", "-A", "trust", "-E", "UTF8", "--no-sync"])
        .stdout(Stdio::null())
        .output()
        .expect("initdb runs");
    assert!(
        initdb.status.success(),
        "initdb failed: {}",
        String::from_utf8_lossy(&initdb.stderr)
    );
    watch_for_exit(as_user.as_deref(), &bin, &dir);
    for _ in 0..5 {
        let port = free_port();
        let started = command_as(as_user.as_deref(), &bin.join("pg_ctl"))
            .arg("-D")
            .arg(&data)
            .arg("-l")
            .arg(dir.join("server.log"))
            .args(["-w", "-t", "60", "-o"])
            .arg(format!(
                "-p {port} -c listen_addresses=127.0.0.1 -c unix_socket_directories={} \
                 -c max_connections=400 -c fsync=off",
                dir.display()
            ))
            .arg("start")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("pg_ctl runs");
        if started.success() {
            return Some(Cluster { bin, port, as_user });
        }
    }
    let log = std::fs::read_to_string(dir.join("server.log")).unwrap_or_default();
    panic!("the PostgreSQL server did not start; its log:\n{log}");
}

/// A port of 127.0.0.1 free a moment ago.
fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("a free port");
    listener.local_addr().expect("its address").port()
}

/// Starts a detached shell that waits for this process to end, then stops the server at once and
/// removes its folder.
fn watch_for_exit(as_user: Option<&str>, bin: &Path, dir: &Path) {
    let runuser = as_user.map_or(String::new(), |user| format!("runuser -u {user} -- "));
    let script = format!(
        "cd /; while kill -0 {pid} 2>/dev/null; do sleep 0.5; done; \
         {runuser}'{pg_ctl}' -D '{data}' stop -m immediate; rm -rf '{dir}'",
        pid = std::process::id(),
        pg_ctl = bin.join("pg_ctl").display(),
        data = dir.join("data").display(),
        dir = dir.display(),
    );
    // The outer shell returns at once; the watchdog runs on in the background, detached.
    let detached = format!("( {script} ) </dev/null >/dev/null 2>&1 &");
    let started = Command::new("sh")
        .args(["-c", &detached])
        .status()
        .expect("the watchdog starts");
    assert!(started.success(), "the watchdog started");
}
