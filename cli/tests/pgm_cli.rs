//! `hexcpg train`, `hexcpg evaluate` and `hexcpg bench --pgm` through the built binary: the
//! JSON contracts, reproducibility and the clear errors (exit status 2) on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use hexcpg_policy::pgm::synthetic;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_hexcpg")
}

fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("the binary runs")
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("hexcpg-pgm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A synthetic dataset file and a model trained on it with the CLI (once per test binary).
fn fixtures() -> &'static (PathBuf, PathBuf) {
    static F: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    F.get_or_init(|| {
        let d = dir();
        let ds = d.join("ds.json");
        std::fs::write(&ds, synthetic::dataset(200, 11).to_json()).unwrap();
        let model = d.join("model.json");
        let o = run(&[
            "train",
            "--dataset",
            ds.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
            "--epochs",
            "200",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (ds, model)
    })
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn assert_exit2(o: &Output, needle: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(e.starts_with("error: "), "{e}");
    assert!(e.contains(needle), "expected {needle:?} in {e}");
}

#[test]
fn train_json_reports_every_factor_and_is_reproducible() {
    let (ds, model) = fixtures();
    let d = dir();
    let again = d.join("again.json");
    let o = run(&[
        "train",
        "--dataset",
        ds.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--epochs",
        "200",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = v["factors"].as_array().unwrap();
    assert_eq!(f.len(), 9);
    for x in f {
        assert!(x["heldout_loss"].as_f64().unwrap() < x["heldout_loss_initial"].as_f64().unwrap());
        assert!(x["heldout_accuracy"].as_f64().is_some());
    }
    assert_eq!(
        std::fs::read(model).unwrap(),
        std::fs::read(&again).unwrap(),
        "same seed, same bytes"
    );
}

fn evaluate_json(model: &Path, ds: &Path, threads: &str) -> serde_json::Value {
    let o = run(&[
        "evaluate",
        "--model",
        model.to_str().unwrap(),
        "--dataset",
        ds.to_str().unwrap(),
        "--paths",
        "2",
        "--runs",
        "1",
        "--terrains",
        "flat,nonflat",
        "--json",
        "--threads",
        threads,
        "--seed",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn evaluate_json_contract_same_seed_same_json_any_thread_count() {
    let (ds, model) = fixtures();
    let a = evaluate_json(model, ds, "1");
    let b = evaluate_json(model, ds, "2");
    assert_eq!(a, b);
    assert_eq!(a["settings"]["roughness_radius"], 1.0);
    let rows = a["results"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 4, "2 terrains x 4 controllers");
    for r in rows {
        for k in [
            "terrain",
            "path",
            "controller",
            "runs",
            "successes",
            "mean_cross_track_m",
            "mean_cross_track_worst_removed_m",
            "mean_cross_track_success_m",
            "falls",
        ] {
            assert!(r.get(k).is_some(), "missing {k} in {r}");
        }
        assert_eq!(r["runs"], 1);
        let s = r["successes"].as_u64().unwrap();
        assert_eq!(r["mean_cross_track_success_m"].is_null(), s == 0);
        assert!(["flat", "nonflat"].contains(&r["terrain"].as_str().unwrap()));
        assert!(["pgm", "tripod", "tuned-tripod", "oracle"]
            .contains(&r["controller"].as_str().unwrap()));
    }
}

#[test]
fn bench_pgm_prints_the_timings() {
    let (_, model) = fixtures();
    let o = run(&[
        "bench",
        "--pgm",
        "--model",
        model.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = v["beam_search_ms"].as_f64().unwrap();
    let c = v["controller_ms_per_period"].as_f64().unwrap();
    assert!(b > 0.0 && c > 0.0, "{v}");
}

#[test]
fn bad_model_files_are_clear_errors() {
    let d = dir();
    let missing = d.join("nope.json");
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            missing.to_str().unwrap(),
            "--controllers",
            "pgm",
        ]),
        "cannot read model",
    );
    let corrupt = d.join("corrupt.json");
    std::fs::write(
        &corrupt,
        "{\"format\": \"hexcpg-pgm-model\", \"version\": 1, \"factors\": [",
    )
    .unwrap();
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            corrupt.to_str().unwrap(),
            "--controllers",
            "pgm",
        ]),
        "not a valid PGM model file",
    );
    let wrong = d.join("wrong.json");
    std::fs::write(&wrong, "{\"hello\": 1}").unwrap();
    assert_exit2(
        &run(&["bench", "--pgm", "--model", wrong.to_str().unwrap()]),
        "not a valid PGM model file",
    );
}

#[test]
fn a_dataset_with_missing_fields_is_a_clear_error() {
    let d = dir();
    let bad = d.join("bad_ds.json");
    std::fs::write(
        &bad,
        r#"{"format":"hexcpg-ga-dataset","version":1,"config":{},"runs":[],"records":[{"obstacle_height":0.0}]}"#,
    )
    .unwrap();
    let out = d.join("m.json");
    assert_exit2(
        &run(&[
            "train",
            "--dataset",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "missing field",
    );
    assert!(!out.exists());
    let (_, model) = fixtures();
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            model.to_str().unwrap(),
            "--dataset",
            bad.to_str().unwrap(),
            "--controllers",
            "oracle",
        ]),
        "missing field",
    );
}

#[test]
fn bad_paths_and_flags_are_clear_errors() {
    let d = dir();
    let (_, model) = fixtures();
    let m = model.to_str().unwrap();
    let one = d.join("one.json");
    std::fs::write(&one, r#"{"waypoints": [[0, 0]]}"#).unwrap();
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            m,
            "--controllers",
            "pgm",
            "--path",
            one.to_str().unwrap(),
        ]),
        "at least 2",
    );
    let nan = d.join("nan.json");
    std::fs::write(&nan, r#"{"waypoints": [[0, 0], [1, NaN]]}"#).unwrap();
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            m,
            "--controllers",
            "pgm",
            "--path",
            nan.to_str().unwrap(),
        ]),
        "not a valid path file",
    );
    let null = d.join("null.json");
    std::fs::write(&null, r#"{"waypoints": [[0, 0], [1, null]]}"#).unwrap();
    assert_exit2(
        &run(&[
            "evaluate",
            "--model",
            m,
            "--controllers",
            "pgm",
            "--path",
            null.to_str().unwrap(),
        ]),
        "waypoints[1][1]",
    );
    assert_exit2(&run(&["evaluate", "--model", m, "--paths", "4"]), "path");
    assert_exit2(
        &run(&["evaluate", "--model", m, "--terrains", "moon"]),
        "terrain",
    );
    assert_exit2(
        &run(&["evaluate", "--model", m, "--controllers", "magic"]),
        "controller",
    );
    assert_exit2(
        &run(&["evaluate", "--model", m, "--switch-margin", "-1"]),
        "--switch-margin",
    );
    assert_exit2(&run(&["evaluate", "--model", m, "--runs", "0"]), "--runs");
    assert_exit2(
        &run(&["evaluate", "--model", m, "--roughness-radius", "0"]),
        "--roughness-radius",
    );
    assert_exit2(
        &run(&["evaluate", "--model", m, "--roughness-radius", "NaN"]),
        "--roughness-radius",
    );
    let (ds, _) = fixtures();
    let out = d.join("x.json");
    let train_with = |flag: &str, value: &str| {
        run(&[
            "train",
            "--dataset",
            ds.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            flag,
            value,
        ])
    };
    assert_exit2(&train_with("--holdout", "2"), "holdout");
    assert_exit2(
        &train_with("--roughness-label", "mean"),
        "--roughness-label",
    );
}

/// One outcome per episode (docs/design.md section 10): in the evaluation's rows no episode is
/// both a success and a fall (or a time-out), and each path's successes, falls and time-outs
/// add up to its runs. (The rule itself, a period that both falls and comes within the goal
/// radius ends as a fall, is tested on the env: `tests/test_env.py`.)
#[test]
fn a_fall_at_the_goal_is_a_fall_and_only_a_fall() {
    let d = dir().join("one-outcome");
    let o = run(&[
        "evaluate",
        "--controllers",
        "pgm",
        "--seeds",
        "1",
        "--runs",
        "6",
        "--paths",
        "2",
        "--terrains",
        "nonflat",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("results.json")).unwrap()).unwrap();
    let eps = r["episodes"].as_array().unwrap();
    assert_eq!(eps.len(), 6);
    for e in eps {
        let flags = ["success", "fell", "timed_out"].map(|k| e[k].as_bool().unwrap());
        assert_eq!(flags.iter().filter(|f| **f).count(), 1, "{e}");
    }
    for t in r["results"].as_array().unwrap() {
        let n = |k: &str| t[k].as_u64().unwrap_or_else(|| panic!("{k} in {t}"));
        assert_eq!(
            n("successes") + n("falls") + n("timeouts"),
            n("runs"),
            "{t}"
        );
    }
}
