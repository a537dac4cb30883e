//! MP4 videos (H.264) of rendered frames: OpenH264 encodes, `mp4` writes the container.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use bytes::Bytes;
use hexcpg_env::render::{check_fps, CameraKind, RenderConfig, Renderer};
use hexcpg_env::{ConfigError, Episode};
use hexcpg_policy::control::Controller;
use hexcpg_policy::eval::{
    run_episode_observed, thread_pool, ControllerFactory, ControllerKind, EpisodeResult,
    EpisodeSpec, EvalReport, EvalTerrain,
};
use hexcpg_policy::ga::dataset::Dataset;
use hexcpg_policy::pgm::PgmModel;
use hexcpg_policy::progress::Progress;
use mp4::{
    AvcConfig, FourCC, MediaConfig, Mp4Config, Mp4Sample, Mp4Writer, TrackConfig, TrackType,
};
use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, QpRange, RateControlMode,
};
use openh264::formats::{RgbSliceU8, YUVBuffer};
use openh264::OpenH264API;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Checks what a video adds to a frame's own bounds: even sizes (YUV 4:2:0) and a frame rate
/// in (0, 1000]; the error names the flags.
pub fn check_video(width: usize, height: usize, fps: f64) -> Result<(), String> {
    if !width.is_multiple_of(2) || !height.is_multiple_of(2) {
        return Err(format!(
            "--width and --height: a video needs even sizes, got {width} x {height}"
        ));
    }
    check_fps(fps).map_err(|_| format!("--fps: must be in (0, 1000] frames per second, got {fps}"))
}

/// Time units per second of the video track.
const TRACK_TIMESCALE: u32 = 90_000;

/// Writes RGB8 frames of one size to an MP4 file; the file appears, complete, on
/// [`VideoWriter::finish`] (it is written beside it first, then renamed).
pub struct VideoWriter {
    encoder: Encoder,
    mp4: Mp4Writer<BufWriter<File>>,
    width: usize,
    height: usize,
    frame_duration: u32,
    frames: u64,
    track: bool,
    tmp: PathBuf,
    path: PathBuf,
}

fn nal_units(annex_b: &[u8]) -> Vec<&[u8]> {
    // Split at the start codes 00 00 01 (a 00 00 00 01 code leaves a trailing zero that is
    // trimmed from the unit before it).
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= annex_b.len() {
        if annex_b[i] == 0 && annex_b[i + 1] == 0 && annex_b[i + 2] == 1 {
            starts.push(i + 3);
            i += 3;
        } else {
            i += 1;
        }
    }
    let mut out = Vec::with_capacity(starts.len());
    for (k, &s) in starts.iter().enumerate() {
        let mut e = if k + 1 < starts.len() {
            starts[k + 1] - 3
        } else {
            annex_b.len()
        };
        while e > s && annex_b[e - 1] == 0 {
            e -= 1;
        }
        if e > s {
            out.push(&annex_b[s..e]);
        }
    }
    out
}

impl VideoWriter {
    /// A video of `width` x `height` (each even) at `fps` frames per second at `path`.
    pub fn create(
        path: &Path,
        width: usize,
        height: usize,
        fps: f64,
    ) -> Result<VideoWriter, String> {
        check_video(width, height, fps)?;
        // Constant quality (no rate control, so no frame is ever skipped): flat-shaded frames
        // compress well at QP 24-30.
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps((width * height * 4) as u32))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Off)
            .qp(QpRange::new(24, 30))
            .skip_frames(false);
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| format!("video encoder: {e}"))?;
        let file_name = path
            .file_name()
            .ok_or_else(|| format!("--video {}: not a file name", path.display()))?;
        let tmp = path.with_file_name(format!(".{}.tmp", file_name.to_string_lossy()));
        let file = File::create(&tmp).map_err(|e| format!("--video {}: {e}", path.display()))?;
        let mp4 = Mp4Writer::write_start(
            BufWriter::new(file),
            &Mp4Config {
                major_brand: FourCC::from(*b"isom"),
                minor_version: 512,
                compatible_brands: vec![
                    FourCC::from(*b"isom"),
                    FourCC::from(*b"iso2"),
                    FourCC::from(*b"avc1"),
                    FourCC::from(*b"mp41"),
                ],
                timescale: 1000,
            },
        )
        .map_err(|e| format!("--video {}: {e}", path.display()))?;
        Ok(VideoWriter {
            encoder,
            mp4,
            width,
            height,
            frame_duration: (TRACK_TIMESCALE as f64 / fps).round().max(1.0) as u32,
            frames: 0,
            track: false,
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// Appends one frame: row-major RGB8, `height * width * 3` bytes.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), String> {
        assert_eq!(rgb.len(), self.width * self.height * 3, "frame size");
        let yuv = YUVBuffer::from_rgb_source(RgbSliceU8::new(rgb, (self.width, self.height)));
        let bits = self
            .encoder
            .encode(&yuv)
            .map_err(|e| format!("video encoder: {e}"))?;
        let is_sync = matches!(bits.frame_type(), FrameType::IDR | FrameType::I);
        let annex_b = bits.to_vec();
        let mut sample = Vec::with_capacity(annex_b.len() + 16);
        let (mut sps, mut pps) = (None, None);
        for nal in nal_units(&annex_b) {
            match nal[0] & 0x1f {
                7 => sps = Some(nal.to_vec()),
                8 => pps = Some(nal.to_vec()),
                _ => {
                    sample.extend_from_slice(&(nal.len() as u32).to_be_bytes());
                    sample.extend_from_slice(nal);
                }
            }
        }
        if !self.track {
            let (Some(sps), Some(pps)) = (sps, pps) else {
                return Err("video encoder: the first frame has no SPS/PPS".into());
            };
            self.mp4
                .add_track(&TrackConfig {
                    track_type: TrackType::Video,
                    timescale: TRACK_TIMESCALE,
                    language: "und".into(),
                    media_conf: MediaConfig::AvcConfig(AvcConfig {
                        width: self.width as u16,
                        height: self.height as u16,
                        seq_param_set: sps,
                        pic_param_set: pps,
                    }),
                })
                .map_err(|e| format!("video: {e}"))?;
            self.track = true;
        }
        self.mp4
            .write_sample(
                1,
                &Mp4Sample {
                    start_time: self.frames * self.frame_duration as u64,
                    duration: self.frame_duration,
                    rendering_offset: 0,
                    is_sync,
                    bytes: Bytes::from(sample),
                },
            )
            .map_err(|e| format!("video: {e}"))?;
        self.frames += 1;
        Ok(())
    }

    /// Closes the file and moves it into place; returns the number of frames.
    pub fn finish(mut self) -> Result<u64, String> {
        self.mp4.write_end().map_err(|e| format!("video: {e}"))?;
        drop(self.mp4);
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| format!("--video {}: {e}", self.path.display()))?;
        Ok(self.frames)
    }
}

/// What a video shows and how: image size and camera, and frames per simulated second.
/// Defaults: 480 x 480, the chase camera, 30 frames/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoSettings {
    /// Image size and camera.
    pub render: RenderConfig,
    /// Frames per simulated second (the video plays in real time), in (0, 1000].
    pub fps: f64,
}

impl Default for VideoSettings {
    fn default() -> Self {
        VideoSettings {
            render: RenderConfig::default(),
            fps: 30.0,
        }
    }
}

impl VideoSettings {
    /// Settings from the CLI's `--camera`, `--width`, `--height`, `--fps`; the error names
    /// the flag.
    pub fn from_flags(camera: &str, width: usize, height: usize, fps: f64) -> Result<Self, String> {
        let camera = CameraKind::parse(camera).map_err(|e| format!("--{e}"))?;
        let render = RenderConfig {
            width,
            height,
            camera,
        };
        render.validate().map_err(|e| format!("--{e}"))?;
        check_video(width, height, fps)?;
        Ok(VideoSettings { render, fps })
    }
}

/// The video of one episode as it runs: [`EpisodeVideo::begin`] after the reset,
/// [`EpisodeVideo::flush`] after every step (it renders the frames the episode recorded
/// within the period), [`EpisodeVideo::finish`] at the end.
pub struct EpisodeVideo {
    renderer: Renderer,
    writer: VideoWriter,
    fps: f64,
}

impl EpisodeVideo {
    /// A video at `path` with `settings`.
    pub fn create(path: &Path, settings: &VideoSettings) -> Result<EpisodeVideo, String> {
        let renderer = Renderer::new(settings.render).map_err(|e| e.to_string())?;
        let writer = VideoWriter::create(
            path,
            settings.render.width,
            settings.render.height,
            settings.fps,
        )?;
        Ok(EpisodeVideo {
            renderer,
            writer,
            fps: settings.fps,
        })
    }

    /// Starts recording `ep` (its first frame now).
    pub fn begin(&mut self, ep: &mut Episode) -> Result<(), String> {
        ep.record_frames(self.fps).map_err(|e| e.to_string())?;
        self.flush(ep)
    }

    /// Renders and encodes the frames `ep` recorded since the last call.
    pub fn flush(&mut self, ep: &mut Episode) -> Result<(), String> {
        for f in ep.take_frames() {
            let img = self.renderer.render(ep, &f);
            self.writer.push(img)?;
        }
        Ok(())
    }

    /// Writes the file; returns the number of frames.
    pub fn finish(self) -> Result<u64, String> {
        self.writer.finish()
    }
}

// ---------------------------------------------------------------------------------------------
// Videos of evaluation episodes (`hexcpg rollout --video`, `hexcpg evaluate --video`)

/// [`run_episode`] with a video of the episode written to `path` (the same episode and result:
/// recording frames does not change the simulation).
pub fn run_episode_video(
    spec: &EpisodeSpec,
    controller: &mut dyn Controller,
    path: &Path,
    video: &VideoSettings,
) -> Result<(EpisodeResult, u64), String> {
    let mut v = EpisodeVideo::create(path, video)?;
    let mut failure = None;
    let mut started = false;
    let r = run_episode_observed(
        spec,
        controller,
        |_, _| {},
        |ep| {
            let done = if started { v.flush(ep) } else { v.begin(ep) };
            started = true;
            done.map_err(|e| {
                failure = Some(e.clone());
                ConfigError::invalid("--video", e)
            })
        },
    );
    let r = r.map_err(|e| failure.take().unwrap_or_else(|| e.to_string()))?;
    Ok((r, v.finish()?))
}

/// Which of an evaluation's episodes `hexcpg evaluate --video` films.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoChoice {
    /// The episodes that did not reach the path's end (falls and time-outs).
    Failures,
    /// Every episode.
    All,
}

impl VideoChoice {
    /// Parses `failures` or `all`.
    pub fn parse(s: &str) -> Result<VideoChoice, ConfigError> {
        match s {
            "failures" => Ok(VideoChoice::Failures),
            "all" => Ok(VideoChoice::All),
            _ => Err(ConfigError::invalid(
                "--video-episodes",
                format!("must be failures or all, got {s:?}"),
            )),
        }
    }
}

/// One video written by [`record_videos`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VideoRecord {
    /// File name inside the video folder.
    pub file: String,
    /// Controller name.
    pub controller: String,
    /// Terrain.
    pub terrain: EvalTerrain,
    /// Path id.
    pub path: usize,
    /// Evaluation seed.
    pub seed: u64,
    /// Run index.
    pub run: usize,
    /// Episode seed.
    pub episode_seed: u64,
    /// `success`, `fall` or `timeout`.
    pub outcome: String,
    /// Frames in the video.
    pub frames: u64,
}

/// Films up to `max` of `report`'s episodes chosen by `choice` (in report order) into `dir`,
/// one MP4 each, replaying them with the same controllers (an episode replays bit for bit: a
/// replay that ends differently is an error). Videos are made on a pool of `threads` threads.
#[allow(clippy::too_many_arguments)]
pub fn record_videos(
    specs: &[EpisodeSpec],
    report: &EvalReport,
    model: Option<&PgmModel>,
    dataset: Option<&Dataset>,
    choice: VideoChoice,
    max: usize,
    dir: &Path,
    video: &VideoSettings,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Vec<VideoRecord>, String> {
    let factory = ControllerFactory::new(&report.settings, model, dataset)?;
    let chosen: Vec<(&EpisodeResult, usize, ControllerKind)> = report
        .episodes
        .iter()
        .filter(|e| choice == VideoChoice::All || !e.success)
        .take(max)
        .map(|e| {
            let i = specs
                .iter()
                .position(|s| {
                    s.terrain == e.terrain && s.path == e.path && s.seed == e.seed && s.run == e.run
                })
                .ok_or_else(|| {
                    format!(
                        "no episode spec for {} path {} run {}",
                        e.terrain.name(),
                        e.path,
                        e.run
                    )
                })?;
            let kind = ControllerKind::parse(&e.controller).map_err(|e| e.to_string())?;
            Ok((e, i, kind))
        })
        .collect::<Result<_, String>>()?;
    std::fs::create_dir_all(dir).map_err(|e| format!("--video {}: {e}", dir.display()))?;
    progress.start("videos", chosen.len() as u64, "videos");
    let out = thread_pool(threads)?.install(|| {
        chosen
            .par_iter()
            .map(|(e, i, kind)| {
                let mut c = factory.make(*kind)?;
                let outcome = if e.success {
                    "success"
                } else if e.fell {
                    "fall"
                } else {
                    "timeout"
                };
                let file = format!(
                    "{}_{}_path{}_seed{}_run{}_{outcome}.mp4",
                    e.controller,
                    e.terrain.name(),
                    e.path,
                    e.seed,
                    e.run
                );
                let (r, frames) = run_episode_video(&specs[*i], c.as_mut(), &dir.join(&file), video)?;
                if (r.success, r.fell, r.time_s) != (e.success, e.fell, e.time_s) {
                    return Err(format!(
                        "the replay of {file} ended differently from the evaluation (a bug: episodes must replay bit for bit)"
                    ));
                }
                progress.inc();
                Ok(VideoRecord {
                    file,
                    controller: e.controller.clone(),
                    terrain: e.terrain,
                    path: e.path,
                    seed: e.seed,
                    run: e.run,
                    episode_seed: e.episode_seed,
                    outcome: outcome.into(),
                    frames,
                })
            })
            .collect::<Result<Vec<_>, String>>()
    });
    progress.finish();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annex_b_splits_at_both_start_codes() {
        let s = [
            0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 1, 0x65, 4, 5,
        ];
        let units = nal_units(&s);
        assert_eq!(
            units,
            vec![&[0x67, 1, 2][..], &[0x68, 3][..], &[0x65, 4, 5][..]]
        );
    }

    #[test]
    fn a_video_of_frames_is_an_mp4_with_every_frame() {
        let dir = std::env::temp_dir().join(format!("hexcpg-video-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mp4");
        let (w, h) = (64, 48);
        let mut v = VideoWriter::create(&path, w, h, 30.0).unwrap();
        for k in 0..20u8 {
            let frame: Vec<u8> = (0..w * h * 3)
                .map(|i| (i as u8).wrapping_add(k * 9))
                .collect();
            v.push(&frame).unwrap();
        }
        assert_eq!(v.finish().unwrap(), 20);
        let f = File::open(&path).unwrap();
        let size = f.metadata().unwrap().len();
        let mp4 = mp4::Mp4Reader::read_header(std::io::BufReader::new(f), size).unwrap();
        let track = mp4.tracks().values().next().unwrap();
        assert_eq!(track.sample_count(), 20);
        assert_eq!((track.width(), track.height()), (64, 48));
        std::fs::remove_dir_all(&dir).unwrap();
        let err = VideoWriter::create(&path, 63, 48, 30.0).err().unwrap();
        assert!(err.contains("even"), "{err}");
    }
}
