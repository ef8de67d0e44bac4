//! A real Slurm: a one-node cluster started by hand in a temporary folder (munged with a fresh
//! key, slurmctld and slurmd without systemd), the job script shipped in docs/slurm submitted as
//! an array with one shard per task and a merge job after it, the merged result checked against
//! the unsharded sweep byte for byte; then one array task killed mid-run, resubmitted (it
//! resumes), merged and checked again. The daemons are stopped by PID and nothing is left
//! running. `.ci/run` installs Debian's slurmctld, slurmd, slurm-client and munge; where they
//! are missing the test says plainly that it did not run (under `CI` it fails).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const PROGRAMS: [&str; 8] = [
    "munged",
    "mungekey",
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "scontrol",
    "scancel",
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Polls `ready` every 100 ms for at most `limit`.
fn wait_for(limit: Duration, mut ready: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if ready() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    ready()
}

/// A running one-node cluster; dropping it cancels every job, waits for the queue to empty and
/// stops the daemons by PID.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    daemons: Vec<Child>,
}

impl Cluster {
    fn command(&self, program: &str) -> Command {
        let mut command = Command::new(program);
        command.env("SLURM_CONF", &self.conf);
        command
    }

    fn output(&self, program: &str, args: &[&str]) -> String {
        let out = self.command(program).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{program} {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }

    fn queue_empty(&self) -> bool {
        self.command("squeue")
            .arg("-h")
            .output()
            .is_ok_and(|o| o.status.success() && o.stdout.iter().all(u8::is_ascii_whitespace))
    }

    fn start() -> Cluster {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let t = dir.path().to_path_buf();
        for sub in ["munge", "state", "spool", "log"] {
            std::fs::create_dir_all(t.join(sub)).unwrap();
        }
        // munged refuses a socket folder others cannot enter.
        for folder in [t.clone(), t.join("munge")] {
            std::fs::set_permissions(&folder, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout)
            .unwrap()
            .trim()
            .to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
        let total_mib = meminfo
            .lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map_or(2048, |kb| kb / 1024);
        let p = |name: &str| t.join(name).display().to_string();
        let conf = format!(
            "ClusterName=ci\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={socket}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nMpiDefault=none\n\
             SwitchType=switch/none\nReturnToService=2\nSlurmctldPort=16817\nSlurmdPort=16818\n\
             StateSaveLocation={state}\nSlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={ctld_pid}\nSlurmdPidFile={d_pid}\n\
             SlurmctldLogFile={ctld_log}\nSlurmdLogFile={d_log}\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory} State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n\
             SchedulerParameters=kill_invalid_depend,batch_sched_delay=0\n",
            socket = p("munge/munge.socket"),
            state = p("state"),
            spool = p("spool"),
            ctld_pid = p("slurmctld.pid"),
            d_pid = p("slurmd.pid"),
            ctld_log = p("log/slurmctld.log"),
            d_log = p("log/slurmd.log"),
            memory = total_mib.saturating_sub(1024).max(512),
        );
        let conf_path = t.join("slurm.conf");
        std::fs::write(&conf_path, conf).unwrap();
        let key = t.join("munge/munge.key");
        let made = Command::new("mungekey")
            .args(["-c", "-k"])
            .arg(&key)
            .output()
            .unwrap();
        assert!(made.status.success(), "mungekey: {made:?}");
        let mut cluster = Cluster {
            dir,
            conf: conf_path.clone(),
            daemons: Vec::new(),
        };
        let quiet = |mut c: Command| {
            c.stdout(Stdio::null()).stderr(Stdio::null());
            c.spawn().unwrap()
        };
        let mut munged = Command::new("munged");
        munged.arg("-F").args([
            format!("--key-file={}", key.display()),
            format!("--socket={}", p("munge/munge.socket")),
            format!("--pid-file={}", p("munge/munged.pid")),
            format!("--log-file={}", p("log/munged.log")),
            format!("--seed-file={}", p("munge/munged.seed")),
        ]);
        cluster.daemons.push(quiet(munged));
        assert!(
            wait_for(Duration::from_secs(10), || t
                .join("munge/munge.socket")
                .exists()),
            "munged did not open its socket"
        );
        for daemon in ["slurmctld", "slurmd"] {
            let mut command = cluster.command(daemon);
            command.arg("-D").arg("-f").arg(&conf_path);
            cluster.daemons.push(quiet(command));
        }
        let ping = || {
            cluster
                .command("scontrol")
                .arg("ping")
                .output()
                .is_ok_and(|o| o.status.success())
        };
        assert!(
            wait_for(Duration::from_secs(30), ping),
            "slurmctld does not answer"
        );
        let idle = || {
            cluster
                .command("sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        };
        assert!(
            wait_for(Duration::from_secs(30), idle),
            "the node never became idle"
        );
        cluster
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Jobs outlive the daemons: cancel them and let the queue empty first.
        let _ = self.command("scancel").args(["--user", "root"]).output();
        wait_for(Duration::from_secs(30), || self.queue_empty());
        for daemon in self.daemons.iter_mut().rev() {
            let _ = daemon.kill();
            let _ = daemon.wait();
        }
        let _ = &self.dir;
    }
}

/// The sweep the cluster runs: 24 Husky rows, six a shard.
const SWEEP: &str =
    "--robot husky --vary control.k_omega=1:6:1 --vary control.r_switch_m=0.2,0.35,0.5,0.65";

fn files(dir: &Path) -> Vec<Vec<u8>> {
    ["sweep.json", "sweep.csv", "sweep.png"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap_or_default())
        .collect()
}

fn slurm_installed() -> bool {
    PROGRAMS.iter().all(|p| {
        Command::new("sh")
            .args(["-c", &format!("command -v {p}")])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn a_sweep_runs_as_a_slurm_array_and_a_killed_task_resumes() {
    if !slurm_installed() {
        let why = "Slurm and munge are not installed (apt-get install slurmctld slurmd \
                   slurm-client munge; .ci/run does)";
        assert!(std::env::var_os("CI").is_none(), "CI is set but {why}");
        eprintln!("a_sweep_runs_as_a_slurm_array_and_a_killed_task_resumes: did not run: {why}");
        return;
    }
    let work = tempfile::tempdir().unwrap();
    let binary = env!("CARGO_BIN_EXE_pathreel");
    // The unsharded sweep, run here.
    let reference = work.path().join("reference");
    let mut args: Vec<&str> = vec!["sweep"];
    args.extend(SWEEP.split_whitespace());
    args.extend(["--quiet", "--out", reference.to_str().unwrap()]);
    let done = Command::new(binary).args(&args).output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let expected = files(&reference);

    let started = Instant::now();
    let cluster = Cluster::start();
    let up = started.elapsed();
    let submit = |out: &Path| -> Vec<String> {
        let printed = cluster
            .command(root().join("docs/slurm/submit.sh").to_str().unwrap())
            .args(["4", out.to_str().unwrap()])
            .env("SWEEP", SWEEP)
            .env("PATHREEL", binary)
            .current_dir(work.path())
            .output()
            .unwrap();
        assert!(
            printed.status.success(),
            "{}",
            String::from_utf8_lossy(&printed.stderr)
        );
        String::from_utf8(printed.stdout)
            .unwrap()
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    let logs = |out: &Path| -> String {
        std::fs::read_dir(out)
            .map(|entries| {
                entries
                    .flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
                    .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .unwrap_or_default()
    };

    // The array and the merge, untouched.
    let out = work.path().join("array");
    let submitted = Instant::now();
    submit(&out);
    assert!(
        wait_for(Duration::from_secs(240), || cluster.queue_empty()),
        "the jobs did not finish in 240 s"
    );
    let array_s = submitted.elapsed();
    assert_eq!(files(&out.join("sweep")), expected, "{}", logs(&out));

    // One task killed mid-run, then resubmitted alone: it resumes; the merge runs again.
    let out = work.path().join("killed");
    let ids = submit(&out);
    let rows = out.join("shard-2/rows.jsonl");
    let kept = || std::fs::read_to_string(&rows).map_or(0, |t| t.lines().count().saturating_sub(1));
    assert!(
        wait_for(Duration::from_secs(120), || kept() >= 1),
        "task 2 wrote no row: {}",
        logs(&out)
    );
    cluster.output("scancel", &[&format!("{}_2", ids[0])]);
    assert!(wait_for(Duration::from_secs(120), || cluster.queue_empty()));
    let after_kill = kept();
    assert!(after_kill < 6, "task 2 finished before it was killed");
    assert!(
        !out.join("sweep/sweep.json").exists(),
        "the merge ran without task 2"
    );
    let again = cluster
        .command("sbatch")
        .args(["--parsable", "--array=2"])
        .arg(format!("--output={}/slurm-again-%A_%a.out", out.display()))
        .arg(root().join("docs/slurm/sweep.sbatch"))
        .args([out.to_str().unwrap(), "4"])
        .env("SWEEP", SWEEP)
        .env("PATHREEL", binary)
        .env("PATHREEL_ROOT", root())
        .current_dir(work.path())
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let job = String::from_utf8(again.stdout).unwrap().trim().to_string();
    cluster.output(
        "sbatch",
        &[
            "--parsable",
            "--kill-on-invalid-dep=yes",
            &format!("--dependency=afterok:{job}"),
            &format!("--output={}/slurm-merge-again-%j.out", out.display()),
            "--wrap",
            &format!(
                "PATHREEL={binary} {} {}",
                root().join("scripts/sweep-merge.sh").display(),
                out.display()
            ),
        ],
    );
    assert!(wait_for(Duration::from_secs(240), || cluster.queue_empty()));
    assert_eq!(files(&out.join("sweep")), expected, "{}", logs(&out));
    eprintln!(
        "slurm: cluster up in {:.1} s; the 4-task array and its merge in {:.1} s; task 2 killed \
         with {after_kill} of its 6 rows kept, resumed and merged: the same files",
        up.as_secs_f64(),
        array_s.as_secs_f64()
    );
    drop(cluster);
}
