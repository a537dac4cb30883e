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
    let ds = hexcpg_policy::ga::dataset::Dataset::from_json(&text).unwrap();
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
    assert!((2..6).contains(&at), "killed at generation {at}");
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
        (&["--fall-penalty", "-1"], "--fall-penalty"),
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

#[test]
fn validate_rescores_every_record_on_unseen_fields() {
    let d = tmpdir("validate");
    let ds = d.join("d.json");
    let o = ga(TINY, &["--out", ds.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let validate = |threads: &str, out: &Path| {
        Command::new(exe())
            .args(["validate", "--dataset", ds.to_str().unwrap(), "--out"])
            .arg(out)
            .args([
                "--fields",
                "2",
                "--seconds",
                "1",
                "--quiet",
                "--json",
                "--threads",
                threads,
            ])
            .output()
            .unwrap()
    };
    let (one, two) = (d.join("v1.json"), d.join("v2.json"));
    let r = validate("1", &one);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let report: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert!(validate("2", &two).status.success());
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    let v = hexcpg_policy::ga::dataset::Dataset::from_json(&std::fs::read_to_string(&one).unwrap())
        .unwrap();
    let orig =
        hexcpg_policy::ga::dataset::Dataset::from_json(&std::fs::read_to_string(&ds).unwrap())
            .unwrap();
    assert_eq!(report["records"], v.records.len());
    assert_eq!(report["rollouts"], 2 * v.records.len());
    for (a, b) in v.records.iter().zip(&orig.records) {
        let val = a.validation.as_ref().expect("every record validated");
        assert_eq!((val.fields, val.seconds), (2, 1.0));
        assert!(val.fitness.is_finite() && (0.0..=1.0).contains(&val.fell_fraction));
        assert_eq!(a.pgm, b.pgm, "validation leaves the record itself alone");
        assert!(b.validation.is_none());
    }

    for (args, needle) in [
        (vec!["--dataset", "/nonexistent.json"], "--dataset"),
        (vec!["--fields", "0"], "--fields"),
        (vec!["--seconds", "0.1"], "--seconds"),
        (vec!["--fall-penalty", "-2"], "--fall-penalty"),
    ] {
        let mut cmd = Command::new(exe());
        cmd.arg("validate");
        if args[0] != "--dataset" {
            cmd.args(["--dataset", ds.to_str().unwrap()]);
        }
        let r = cmd
            .args(&args)
            .args(["--out", d.join("bad.json").to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!d.join("bad.json").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn merge_concatenates_two_sweeps_and_refuses_bad_input() {
    let d = tmpdir("merge");
    let (a, b, m) = (d.join("a.json"), d.join("b.json"), d.join("m.json"));
    let o = ga(TINY, &["--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut other: Vec<&str> = TINY.to_vec();
    let s = other.iter().position(|a| *a == "--seed").unwrap();
    other[s + 1] = "4";
    let o = ga(&other, &["--out", b.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merge = |files: &str, out: &Path| {
        Command::new(exe())
            .args(["merge", "--json", "--datasets", files, "--out"])
            .arg(out)
            .output()
            .unwrap()
    };
    let both = format!("{},{}", a.display(), b.display());
    let o = merge(&both, &m);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let load = |p: &Path| {
        hexcpg_policy::ga::dataset::Dataset::from_json(&std::fs::read_to_string(p).unwrap())
            .unwrap()
    };
    let (da, db, dm) = (load(&a), load(&b), load(&m));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["records"], da.records.len() + db.records.len());
    assert_eq!(dm.runs.len(), da.runs.len() + db.runs.len());
    assert_eq!(dm.records[da.records.len()].provenance.run, da.runs.len());
    assert_eq!(dm.config["merged"][0]["seed"], 3);
    assert_eq!(dm.config["merged"][1]["seed"], 4);

    let twice = format!("{},{}", a.display(), a.display());
    for (files, needle) in [
        (twice.as_str(), "repeats GA run"),
        (a.to_str().unwrap(), "at least 2"),
        (
            &format!("{},/nonexistent.json", a.display()) as &str,
            "--datasets",
        ),
    ] {
        let bad = d.join("bad.json");
        let o = merge(files, &bad);
        assert_eq!(o.status.code(), Some(2), "{files}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{files}: {err}");
        assert!(!bad.exists());
    }
    std::fs::remove_dir_all(&d).unwrap();
}
