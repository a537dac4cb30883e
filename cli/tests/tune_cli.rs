//! `hexcpg tune-tripod`, the protocol's additions to `hexcpg evaluate` (`--seeds`,
//! `--tuned-tripod`, `totals`, `comparisons`) and the fitted table's `hexcpg conditions` and
//! `hexcpg fit-table` through the built binary, on a few episodes.

use std::path::PathBuf;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hexcpg"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("hexcpg-tune-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

fn assert_exit2(o: &Output, needle: &str) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(e.starts_with("error: "), "{e}");
    assert!(e.contains(needle), "expected {needle:?} in {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
}

/// A two-point search without screening writes the file; `hexcpg evaluate --tuned-tripod` runs
/// its winner on the same episodes and measures what the search measured; the comparisons pair
/// the two tripods.
#[test]
fn tune_tripod_writes_a_file_that_evaluate_runs() {
    let file = dir().join("tuned.json");
    let f = file.to_str().unwrap();
    let sel = ["--seeds", "3", "--runs", "2", "--paths", "2"];
    let mut args = vec![
        "tune-tripod",
        "--a0",
        "0.08",
        "--b",
        "0.05,0.06",
        "--h",
        "0.2",
    ];
    args.extend(sel);
    args.extend(["--keep", "2", "--threads", "2", "--out", f, "--json"]);
    let v = json(&run(&args));
    assert!(v["wall_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(v["out"], f);
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    for key in [
        "format",
        "version",
        "winner",
        "winner_outcome",
        "provisional",
        "provisional_reason",
        "command",
        "gain",
        "grid",
        "selection",
        "schedule",
        "points",
    ] {
        assert_eq!(saved[key], v[key], "{key}");
    }
    assert_eq!(saved["format"], "hexcpg-tuned-tripod");
    assert_eq!(saved["provisional"], true, "2 episodes < 600");
    assert_eq!(saved["selection"]["episodes"], 2);
    assert_eq!(saved["selection"]["seeds"], serde_json::json!([3]));
    assert_eq!(saved["schedule"]["halving"], false);
    assert_eq!(saved["points"].as_array().unwrap().len(), 2);
    assert!(saved["command"]
        .as_str()
        .unwrap()
        .starts_with("hexcpg tune-tripod --a0 0.08 --b 0.05,0.06 --h 0.2 --seeds 3 --runs 2"));
    let winner = &saved["points"][0];
    assert_eq!(winner["rank"], 1);
    assert_eq!(winner["gait"], saved["winner"]);

    let mut args = vec!["evaluate", "--controllers", "tripod,tuned-tripod"];
    args.extend(["--tuned-tripod", f, "--terrains", "nonflat", "--json"]);
    args.extend(sel);
    let e = json(&run(&args));
    for key in [
        "settings",
        "time_limits_s",
        "results",
        "totals",
        "comparisons",
    ] {
        assert!(e.get(key).is_some(), "{key}");
    }
    assert_eq!(e["settings"]["seeds"], serde_json::json!([3]));
    assert_eq!(e["settings"]["tuned_tripod"], saved["winner"]);
    let tuned = e["totals"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["controller"] == "tuned-tripod")
        .unwrap();
    let w = &saved["winner_outcome"];
    assert_eq!(tuned["episodes"], w["episodes"]);
    assert_eq!(tuned["successes"], w["successes"]);
    let (x, y) = (
        tuned["mean_cross_track_m"].as_f64().unwrap(),
        w["mean_cross_track_m"].as_f64().unwrap(),
    );
    assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    let c = &e["comparisons"][0];
    assert_eq!(
        (&c["first"], &c["second"]),
        (&"tripod".into(), &"tuned-tripod".into())
    );
    assert_eq!(c["terrain"], "nonflat");
    assert_eq!(c["episodes"], 2);
    let p = c["mcnemar_p"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p) && c["mcnemar_mid_p"].as_f64().unwrap() <= p);
    for k in [
        "successes",
        "success_ci95",
        "falls",
        "timeouts",
        "mean_cross_track_m",
    ] {
        assert_eq!(c[k].as_array().unwrap().len(), 2, "{k}");
    }
    assert!(c["cross_track_difference_m"]["ci95"].is_array());
}

#[test]
fn bad_flags_are_one_error_line_and_exit_2() {
    let out = dir().join("never.json");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["tune-tripod", "--b", "0.04,0.5", "--out", o],
            "--b = 0.5 is out of range",
        ),
        (
            vec!["tune-tripod", "--seeds", "1-4,100", "--out", o],
            "--seeds: seed 100 is held out for the final report",
        ),
        (
            vec!["tune-tripod", "--runs", "0", "--out", o],
            "--runs = 0 is out of range",
        ),
        (
            vec!["tune-tripod", "--terrains", "mars", "--out", o],
            "--terrains",
        ),
        (
            vec!["evaluate", "--tuned-tripod", "/no/such.json"],
            "--tuned-tripod cannot read /no/such.json",
        ),
        (
            vec!["evaluate", "--seeds", "3-1"],
            "--seeds: \"3-1\": the range's start is above its end",
        ),
        (
            vec!["evaluate", "--controllers", "tripod,dqn"],
            "tuned-tripod",
        ),
    ] {
        assert_exit2(&run(&args), needle);
    }
    assert!(!out.exists(), "nothing written on a bad flag");
    // --seed and --seeds together: clap's usage error, status 2.
    let both = run(&["evaluate", "--seed", "1", "--seeds", "2"]);
    assert_eq!(both.status.code(), Some(2));
}

/// `hexcpg headroom` replays every failure of the base gait with each candidate: the JSON
/// counts add up, a candidate equal to the base gait saves nothing, and bad flags exit 2.
#[test]
fn headroom_replays_the_base_gaits_failures() {
    let file = dir().join("base.json");
    let f = file.to_str().unwrap();
    // A base gait that fails often on the course: a low step.
    json(&run(&[
        "tune-tripod",
        "--a0",
        "0.08",
        "--b",
        "0.02",
        "--h",
        "0.2",
        "--seeds",
        "3",
        "--runs",
        "3",
        "--keep",
        "1",
        "--out",
        f,
        "--json",
    ]));
    let v = json(&run(&[
        "headroom",
        "--tuned-tripod",
        f,
        "--seeds",
        "3",
        "--runs",
        "3",
        "--b",
        "0.02,0.06",
        "--h",
        "0.2",
        "--json",
        "--threads",
        "2",
    ]));
    let episodes = v["episodes"].as_u64().unwrap();
    assert_eq!(episodes, 9);
    let fails = v["failures"].as_array().unwrap();
    let base = |k: &str| v[k].as_u64().unwrap();
    assert_eq!(
        base("base_successes") + base("base_falls") + base("base_timeouts"),
        episodes
    );
    assert_eq!(
        fails.len() as u64,
        base("base_falls") + base("base_timeouts")
    );
    assert!(
        !fails.is_empty(),
        "b = 0.02 m fails somewhere on 9 course episodes"
    );
    assert_eq!(
        v["episodes_simulated"].as_u64().unwrap(),
        episodes + 2 * fails.len() as u64
    );
    let c = v["candidates"].as_array().unwrap();
    assert_eq!(
        c[0]["saved"], 0,
        "switching to the same gait replays the same failure"
    );
    for f in fails {
        assert!(f["switch_at_s"].as_f64().unwrap() <= f["failed_at_s"].as_f64().unwrap());
    }
    // The control replays the successes; switching to the base gait itself breaks none.
    let w = json(&run(&[
        "headroom",
        "--tuned-tripod",
        f,
        "--seeds",
        "3",
        "--runs",
        "3",
        "--b",
        "0.02",
        "--h",
        "0.2",
        "--json",
        "--control-successes",
    ]));
    assert_eq!(w["successes_replayed"], v["base_successes"]);
    assert_eq!(w["candidates"][0]["broken"], 0);
    assert_exit2(&run(&["headroom", "--hold", "0"]), "--hold");
    assert_exit2(&run(&["headroom", "--seeds", "100"]), "--seeds");
    assert_exit2(&run(&["headroom", "--b", "0.5"]), "b");
}

/// `hexcpg conditions` feeds a tiny `hexcpg fit-table`, whose table dataset `hexcpg evaluate
/// --controllers oracle` plays on the fitting episode with the fit's outcome; bad flags give one
/// `error:` line and exit 2.
#[test]
fn conditions_then_a_tiny_fit_then_evaluate_plays_the_table() {
    let d = dir().join("table");
    std::fs::create_dir_all(&d).unwrap();
    let cond = d.join("conditions.json");
    let c = cond.to_str().unwrap();
    let sel = ["--runs", "1", "--paths", "2"];
    let mut args = vec![
        "conditions",
        "--seeds",
        "1,2",
        "--threads",
        "2",
        "--out",
        c,
        "--json",
    ];
    args.extend(sel);
    let v = json(&run(&args));
    assert_eq!(v["format"], "hexcpg-conditions");
    assert_eq!(v["episodes"], 2);
    assert_eq!(v["cells"].as_array().unwrap().len(), 9);
    let order = v["fit_order"].as_array().unwrap().len();
    assert!(order >= 1);
    let table = d.join("table.json");
    let t = table.to_str().unwrap();
    let fit = |extra: &[&str]| {
        let mut a = vec![
            "fit-table",
            "--conditions",
            c,
            "--fit-seeds",
            "1",
            "--confirm-seeds",
            "2",
            "--out",
            t,
        ];
        a.extend(sel);
        a.extend_from_slice(extra);
        run(&a)
    };
    // Bad flags: one line, exit 2, before any episode.
    for (extra, needle) in [
        (
            &["--population", "1"][..],
            "--population = 1 is out of range",
        ),
        (&["--alpha", "2"], "--alpha = 2 is out of range"),
        (&["--sigma", "-0.1"], "--sigma = -0.1 is out of range"),
        (&["--sweeps", "0"], "--sweeps = 0 is out of range"),
        (&["--generations", "x"], "--generations"),
        (&["--bogus"], "--bogus"),
    ] {
        assert_exit2(&fit(extra), needle);
    }
    assert_exit2(&run(&["conditions", "--out", c, "--runs", "-3"]), "--runs");
    let tiny = [
        "--population",
        "2",
        "--generations",
        "1",
        "--sweeps",
        "1",
        "--threads",
        "2",
        "--json",
    ];
    let v = json(&fit(&tiny));
    assert_eq!(v["finished"], true);
    assert_eq!(v["log"].as_array().unwrap().len(), order);
    let ds: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    assert_eq!(ds["format"], "hexcpg-ga-dataset");
    assert_eq!(ds["records"].as_array().unwrap().len(), order);
    assert!(ds["records"][0]["table_bin"]["cells"].is_array());
    assert_eq!(ds["config"]["fit_table"]["log"], v["log"]);
    // The checkpoint is gone once the table is written; the evaluation plays the table
    // through the oracle.
    assert!(!d.join("fit-table-checkpoint.json").exists());
    let mut again = tiny.to_vec();
    again.push("--resume");
    assert_exit2(&fit(&again), "--resume: cannot read the checkpoint");
    let e = json(&run(&[
        "evaluate",
        "--controllers",
        "oracle",
        "--dataset",
        t,
        "--terrains",
        "nonflat",
        "--paths",
        "2",
        "--runs",
        "1",
        "--seed",
        "1",
        "--json",
    ]));
    assert_eq!(e["results"][0]["controller"], "oracle");
    assert_eq!(e["results"][0]["runs"], 1);
    // That episode is the fitting split's one: the evaluation measures what the fit did.
    assert_eq!(e["results"][0]["successes"], v["final_successes"][0]);
    std::fs::remove_dir_all(&d).unwrap();
}
