//! `hexcpg rollout --video` and `hexcpg evaluate --video` through the built binary: the MP4
//! files hold every frame, filming changes no result, bad flags are clear errors (exit 2).

use std::path::PathBuf;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hexcpg"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hexcpg-video-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The number of video samples (frames) and the frame size of an MP4 file.
fn mp4_frames(path: &std::path::Path) -> (u32, u16, u16) {
    let f = std::fs::File::open(path).unwrap();
    let size = f.metadata().unwrap().len();
    let r = mp4::Mp4Reader::read_header(std::io::BufReader::new(f), size).unwrap();
    let t = r.tracks().values().next().unwrap();
    (t.sample_count(), t.width(), t.height())
}

#[test]
fn rollout_video_has_a_frame_per_thirtieth_of_a_second_and_the_same_summary() {
    let d = dir("rollout");
    let video = d.join("walk.mp4");
    let common = [
        "rollout",
        "--terrain",
        "obstacles",
        "--seconds",
        "2",
        "--seed",
        "4",
        "--json",
    ];
    let plain = json(&run(&common));
    let mut args = common.to_vec();
    let v = video.to_str().unwrap();
    args.extend([
        "--video", v, "--camera", "side", "--width", "96", "--height", "64",
    ]);
    let filmed = json(&run(&args));
    // 2 s at 30 frames/s plus the first frame.
    assert_eq!(filmed["video"]["frames"], 61);
    assert_eq!(mp4_frames(&video), (61, 96, 64));
    for key in [
        "distance_m",
        "fitness",
        "final_pose",
        "fell",
        "physics_steps",
    ] {
        assert_eq!(plain[key], filmed[key], "{key}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn evaluate_video_films_the_chosen_episodes_and_lists_them() {
    let d = dir("evaluate");
    let o = run(&[
        "evaluate",
        "--paths",
        "1",
        "--terrains",
        "nonflat",
        "--runs",
        "2",
        "--controllers",
        "tripod",
        "--json",
        "--video",
        d.to_str().unwrap(),
        "--video-episodes",
        "all",
        "--video-max",
        "1",
        "--width",
        "64",
        "--height",
        "64",
        "--fps",
        "4",
    ]);
    let report = json(&o);
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("videos.json")).unwrap()).unwrap();
    let videos = index["videos"].as_array().unwrap();
    assert_eq!(videos.len(), 1, "--video-max 1");
    let v = &videos[0];
    assert_eq!(v["controller"], "tripod");
    assert_eq!(v["run"], 0);
    let time_s = report["results"][0]["mean_time_s"].as_f64();
    let (frames, w, h) = mp4_frames(&d.join(v["file"].as_str().unwrap()));
    assert_eq!((w, h), (64, 64));
    assert_eq!(frames as u64, v["frames"].as_u64().unwrap());
    // 4 frames per simulated second over the run (which lasts at least 10 s).
    assert!(frames >= 40, "{frames} frames; {time_s:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_video_flags_are_clear_errors() {
    let d = dir("bad");
    let f = d.join("x.mp4");
    let f = f.to_str().unwrap();
    for (args, needle) in [
        (vec!["rollout", "--video", f, "--width", "101"], "even"),
        (vec!["rollout", "--video", f, "--width", "8"], "--width"),
        (
            vec!["rollout", "--video", f, "--camera", "front"],
            "--camera",
        ),
        (vec!["rollout", "--video", f, "--fps", "0"], "--fps"),
        (
            vec![
                "evaluate",
                "--video",
                d.to_str().unwrap(),
                "--video-episodes",
                "some",
            ],
            "--video-episodes",
        ),
        (
            vec![
                "evaluate",
                "--video",
                d.to_str().unwrap(),
                "--video-max",
                "0",
            ],
            "--video-max",
        ),
    ] {
        let o = run(&args);
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.starts_with("error: ") && e.contains(needle),
            "{args:?}: {e}"
        );
    }
    assert!(!std::path::Path::new(f).exists());
    std::fs::remove_dir_all(&d).unwrap();
}
