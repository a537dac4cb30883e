//! `hexcpg ga` end to end on tiny budgets: thread-count independence, SIGKILL + `--resume`,
//! and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_hexcpg")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hexcpg-ga-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const TINY: &[&str] = &[
    "--heights",
    "0,0.05",
    "--curvatures",
    "0.4",
    "--population",
    "4",
    "--generations",
    "3",
    "--fields",
    "1",
    "--seconds",
    "1",
    "--seed",
    "3",
    "--quiet",
];

fn ga(args: &[&str], extra: &[&str]) -> std::process::Output {
    Command::new(exe())
        .arg("ga")
        .args(args)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn one_and_two_threads_give_the_same_dataset() {
    let d = tmpdir("threads");
    let one = d.join("one.json");
    let two = d.join("two.json");
    let o = ga(TINY, &["--threads", "1", "--out", one.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = ga(TINY, &["--threads", "2", "--out", two.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = std::fs::read(&one).unwrap();
    let b = std::fs::read(&two).unwrap();
    assert!(a == b, "1 and 2 threads gave different datasets");
    // The finished run removed its checkpoint.
    assert!(!d.join("ga-checkpoint.json").exists());
    let text = String::from_utf8(a).unwrap();
    let ds = hexcpg_policy::dataset::Dataset::from_json(&text).unwrap();
    assert_eq!(ds.runs.len(), 2);
    assert_eq!(ds.runs[0].best_fitness.len(), 3);
    std::fs::remove_dir_all(&d).unwrap();
}

fn checkpoint_generation(p: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(p).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["sweep"]["runs"][0]["ga"]["generation"].as_u64()
}

#[test]
fn killed_and_resumed_run_gives_the_uninterrupted_dataset() {
    let d = tmpdir("resume");
    let budget: Vec<&str> = vec![
        "--heights",
        "0,0.05",
        "--curvatures",
        "0,0.4",
        "--population",
        "6",
        "--generations",
        "6",
        "--fields",
        "1",
        "--seconds",
        "2",
        "--seed",
        "5",
        "--quiet",
    ];
    // The reference: one uninterrupted run on one thread.
    let full = d.join("full.json");
    let ck_full = d.join("ck-full");
    let o = ga(
        &budget,
        &[
            "--threads",
            "1",
            "--out",
            full.to_str().unwrap(),
            "--checkpoint",
            ck_full.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // The same run, killed with SIGKILL once 2 generations are checkpointed.
    let out = d.join("resumed.json");
    let ck = d.join("ck");
    let cp = ck.join("ga-checkpoint.json");
    let mut child = Command::new(exe())
        .arg("ga")
        .args(&budget)
        .args([
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if checkpoint_generation(&cp).unwrap_or(0) >= 2 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run finished before it could be killed"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let at = checkpoint_generation(&cp).unwrap();
    assert!(at >= 2 && at < 6, "killed at generation {at}");
    assert!(!out.exists(), "a killed run must not leave a dataset");

    // Without --resume, an existing checkpoint is not overwritten.
    let o = ga(
        &budget,
        &[
            "--out",
            out.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    // A different sweep cannot resume it.
    let mut other = budget.clone();
    let n = other.len();
    other[n - 2] = "6"; // --seed 6
    let o = ga(
        &other,
        &[
            "--resume",
            "--out",
            out.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("different sweep") && err.contains("seed"),
        "{err}"
    );

    // Resumed (on 2 threads): byte-identical to the uninterrupted 1-thread run.
    let o = ga(
        &budget,
        &[
            "--threads",
            "2",
            "--resume",
            "--json",
            "--out",
            out.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rep["resumed_from_generation"].as_u64(), Some(at));
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&full).unwrap(),
        "resumed dataset differs from the uninterrupted one"
    );

    // A corrupt checkpoint is an error, not a silent restart.
    std::fs::create_dir_all(&ck).unwrap();
    std::fs::write(&cp, "{\"format\": \"hexcpg-ga-checkpoint\", \"sweep\": {").unwrap();
    let out2 = d.join("again.json");
    let o = ga(
        &budget,
        &[
            "--resume",
            "--out",
            out2.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("corrupt checkpoint"));
    assert!(!out2.exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let d = tmpdir("bad");
    let out = d.join("d.json");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--heights", ""], "--heights"),
        (&["--heights", "0,abc"], "--heights"),
        (&["--heights", "0.5"], "--heights"),
        (&["--curvatures", ""], "--curvatures"),
        (&["--curvatures", "3"], "--curvatures"),
        (&["--curvatures", "nan"], "--curvatures"),
        (&["--population", "1"], "--population"),
        (&["--generations", "0"], "--generations"),
        (&["--fields", "0"], "--fields"),
        (&["--seconds", "0.1"], "--seconds"),
        (&["--robots", "spider"], "--robots"),
        (&["--keep", "50"], "--keep"),
        (&["--density", "-1"], "--density"),
        (&["--bogus", "1"], "--bogus"),
    ];
    for (args, needle) in cases {
        let r = Command::new(exe())
            .args(["ga", "--population", "4", "--generations", "1", "--out", o])
            .args(*args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let r = Command::new(exe())
        .args([
            "ga",
            "--population",
            "4",
            "--generations",
            "1",
            "--out",
            "/nonexistent-dir/d.json",
        ])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--out"));
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        0,
        "nothing may be written"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
