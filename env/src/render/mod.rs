//! Software-rasterised 3D pictures of an episode, headless (no display, no OpenGL): the body,
//! every link of the 18-joint legs, the feet (stance feet marked), the terrain's boxes shaded
//! by height, the desired path and the trail, from a camera that follows the robot
//! (docs/design.md section 11).
//!
//! Frames show the simulation's state: a [`RobotSnapshot`] is read from the rapier bodies,
//! now ([`crate::Episode::snapshot`]) or at a fixed rate of simulated time while the episode
//! runs ([`crate::Episode::record_frames`]).

pub mod camera;
mod raster;
pub mod snapshot;

use serde::{Deserialize, Serialize};

pub use camera::{Camera, CameraKind};
pub use snapshot::RobotSnapshot;

use crate::episode::Episode;
use crate::error::ConfigError;
use camera::{add, cross, dot, normalize, scale, sub, V3};
use raster::{mix, shaded, Canvas, Rgb, Target};

/// Smallest and largest image side (pixels).
pub const RENDER_SIDE_RANGE: (usize, usize) = (16, 4096);
/// Largest frame rate of recorded frames (frames per simulated second).
pub const MAX_RENDER_FPS: f64 = 1000.0;

/// What a [`Renderer`] draws. Defaults: 480 x 480 pixels, the chase camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderConfig {
    /// Image width (pixels), in [`RENDER_SIDE_RANGE`].
    pub width: usize,
    /// Image height (pixels), in [`RENDER_SIDE_RANGE`].
    pub height: usize,
    /// The camera.
    pub camera: CameraKind,
}

impl Default for RenderConfig {
    fn default() -> Self {
        RenderConfig {
            width: 480,
            height: 480,
            camera: CameraKind::Chase,
        }
    }
}

impl RenderConfig {
    /// Checks the image size; the error names the field and the range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let (lo, hi) = RENDER_SIDE_RANGE;
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if v < lo || v > hi {
                return Err(ConfigError::invalid(
                    name,
                    format!("must be in [{lo}, {hi}] pixels, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Checks a frame rate of recorded frames: in `(0, MAX_RENDER_FPS]` frames per simulated second.
pub fn check_fps(fps: f64) -> Result<(), ConfigError> {
    if !(fps > 0.0 && fps <= MAX_RENDER_FPS) {
        return Err(ConfigError::invalid(
            "render_fps",
            format!("must be in (0, {MAX_RENDER_FPS}] frames per second, got {fps}"),
        ));
    }
    Ok(())
}

/// Direction towards the light (world frame, unit).
const LIGHT: V3 = [0.331, 0.497, 0.802];
/// Brightness of a face turned away from the light, and the extra of one facing it.
const AMBIENT: f32 = 0.5;
const DIFFUSE: f32 = 0.5;
/// Boxes farther than this from the body (m) are not drawn by the perspective cameras.
const VIEW_RADIUS_M: f32 = 12.0;
/// Widths of the path and trail ribbons (m) and their height above the ground.
const PATH_WIDTH_M: f32 = 0.035;
const TRAIL_WIDTH_M: f32 = 0.03;
const RIBBON_Z_M: f32 = 0.004;
/// Drawn radii (m): links (thicker than their colliders, to read at 480 px) and feet.
const LINK_DRAW_RADIUS_M: f32 = 0.018;
const FOOT_DRAW_SCALE: f32 = 1.5;

const BODY: Rgb = [0.95, 0.55, 0.12];
const BODY_FALLEN: Rgb = [0.78, 0.10, 0.55];
const HEAD: Rgb = [0.25, 0.25, 0.30];
/// Link colours `[coxa, femur, tibia]`, right legs (0-2) and left legs (3-5).
const LINKS_RIGHT: [Rgb; 3] = [[0.30, 0.32, 0.40], [0.20, 0.42, 0.75], [0.16, 0.30, 0.58]];
const LINKS_LEFT: [Rgb; 3] = [[0.30, 0.32, 0.40], [0.50, 0.30, 0.70], [0.38, 0.22, 0.55]];
const FOOT_STANCE: Rgb = [0.10, 0.78, 0.30];
const FOOT_SWING: Rgb = [0.97, 0.97, 0.97];
const PATH: Rgb = [0.15, 0.35, 0.90];
const TRAIL: Rgb = [0.88, 0.16, 0.16];
/// Box colours of the lowest and the tallest (at or above `BOX_TALL_M`) boxes.
const BOX_LOW: Rgb = [0.80, 0.66, 0.42];
const BOX_TALL: Rgb = [0.42, 0.24, 0.16];
const BOX_TALL_M: f32 = 0.12;

/// Draws frames of episodes; keeps its image buffers between frames (no allocation per frame).
#[derive(Debug, Clone)]
pub struct Renderer {
    config: RenderConfig,
    canvas: Canvas,
}

impl Renderer {
    /// A renderer for `config` (validated).
    pub fn new(config: RenderConfig) -> Result<Renderer, ConfigError> {
        config.validate()?;
        Ok(Renderer {
            canvas: Canvas::new(config.width, config.height),
            config,
        })
    }

    /// Its configuration.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// The picture of `episode` with the robot as in `snapshot`: row-major RGB8,
    /// `height * width * 3` bytes. The trail is the episode's trajectory up to the snapshot's
    /// time.
    pub fn render(&mut self, episode: &Episode, snapshot: &RobotSnapshot) -> &[u8] {
        let cfg = self.config;
        let target = snapshot.body_translation;
        let cam = Camera::follow(cfg.camera, target, snapshot.yaw(), cfg.width, cfg.height);
        let canvas = &mut self.canvas;
        canvas.clear_with_ground(&cam);

        let radius = match cfg.camera {
            CameraKind::Top => {
                let half =
                    (cfg.width.max(cfg.height) as f32) / (cfg.width.min(cfg.height) as f32) * 2.5;
                half * std::f32::consts::SQRT_2 + 0.5
            }
            _ => VIEW_RADIUS_M,
        };
        let near = |x: f32, y: f32, r: f32| {
            let (dx, dy) = (x - target[0], y - target[1]);
            dx * dx + dy * dy <= (radius + r) * (radius + r)
        };

        // Terrain boxes, shaded by height.
        let mut tallest = 0f32;
        for o in &episode.terrain().obstacles {
            let (cx, cy) = (o.center[0] as f32, o.center[1] as f32);
            let (hx, hy, h) = (o.half[0] as f32, o.half[1] as f32, o.height as f32);
            if !near(cx, cy, hx.max(hy) * std::f32::consts::SQRT_2) {
                continue;
            }
            tallest = tallest.max(h);
            let (s, c) = (o.yaw as f32).sin_cos();
            let col = mix(BOX_LOW, BOX_TALL, (h / BOX_TALL_M).clamp(0.0, 1.0));
            draw_box(
                canvas,
                &cam,
                [cx, cy, h / 2.0],
                [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]],
                [hx, hy, h / 2.0],
                col,
            );
        }

        // The desired path and the trail, on the ground (above the boxes seen from the top).
        let z = if cfg.camera == CameraKind::Top {
            tallest + RIBBON_Z_M
        } else {
            RIBBON_Z_M
        };
        let pts = episode.path().points();
        for w in pts.windows(2) {
            let (a, b) = (
                [w[0].x as f32, w[0].y as f32],
                [w[1].x as f32, w[1].y as f32],
            );
            if near(a[0], a[1], 1.0) || near(b[0], b[1], 1.0) {
                ribbon(canvas, &cam, a, b, z, PATH_WIDTH_M, PATH);
            }
        }
        let mut last: Option<[f32; 2]> = None;
        let body_xy = [target[0], target[1]];
        let trail = episode
            .trajectory()
            .iter()
            .take_while(|r| r[0] <= snapshot.time + 1e-9)
            .map(|r| [r[1] as f32, r[2] as f32])
            .chain(std::iter::once(body_xy));
        for p in trail {
            if let Some(q) = last {
                if near(p[0], p[1], 1.0) {
                    ribbon(canvas, &cam, q, p, z + 0.001, TRAIL_WIDTH_M, TRAIL);
                }
            }
            last = Some(p);
        }

        // The robot's shadow on the ground, then the robot.
        let geom = &episode.config().geometry;
        robot_faces(snapshot, geom, &mut |pts: &[V3], n: V3, _c: Rgb| {
            if dot(n, LIGHT) <= 0.0 {
                return;
            }
            let mut shadow = [[0f32; 3]; 8];
            for (s, p) in shadow.iter_mut().zip(pts) {
                let t = (p[2] - 0.001).max(0.0) / LIGHT[2];
                *s = sub(*p, scale(LIGHT, t));
            }
            canvas.polygon(&cam, &shadow[..pts.len()], Target::Mask);
        });
        canvas.apply_shadow();
        robot_faces(snapshot, geom, &mut |pts: &[V3], n: V3, c: Rgb| {
            face(canvas, &cam, pts, n, c);
        });
        &self.canvas.rgb
    }
}

/// A lit, culled face: convex polygon `pts` with outward normal `n` and base colour `c`.
fn face(canvas: &mut Canvas, cam: &Camera, pts: &[V3], n: V3, c: Rgb) {
    if !cam.faces(pts[0], n) {
        return;
    }
    let shade = AMBIENT + DIFFUSE * dot(n, LIGHT).max(0.0);
    let depth = cam.fog_depth(cam.to_view(pts[0])[2]);
    canvas.polygon(cam, pts, Target::Color(shaded(c, shade, depth)));
}

/// A box: centre, its three unit axes and half extents along them.
fn draw_box(canvas: &mut Canvas, cam: &Camera, centre: V3, axes: [V3; 3], half: [f32; 3], c: Rgb) {
    box_faces(centre, axes, half, c, &mut |pts, n, c| {
        face(canvas, cam, pts, n, c)
    });
}

fn box_faces(
    centre: V3,
    axes: [V3; 3],
    half: [f32; 3],
    c: Rgb,
    out: &mut impl FnMut(&[V3], V3, Rgb),
) {
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let (u, v) = (scale(axes[i], half[i]), scale(axes[j], half[j]));
        for sign in [1.0f32, -1.0] {
            let n = scale(axes[k], sign);
            let f = add(centre, scale(axes[k], sign * half[k]));
            let quad = [
                sub(sub(f, u), v),
                sub(add(f, u), v),
                add(add(f, u), v),
                add(sub(f, u), v),
            ];
            out(&quad, n, c);
        }
    }
}

/// A flat strip on the ground from `a` to `b` at height `z`, `width` wide, with square ends
/// half a width beyond the points (so that consecutive strips join).
fn ribbon(canvas: &mut Canvas, cam: &Camera, a: [f32; 2], b: [f32; 2], z: f32, width: f32, c: Rgb) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if !(len > 1e-6) {
        return;
    }
    let (ux, uy) = (dx / len * width / 2.0, dy / len * width / 2.0);
    let (nx, ny) = (-uy, ux);
    let quad = [
        [a[0] - ux - nx, a[1] - uy - ny, z],
        [b[0] + ux - nx, b[1] + uy - ny, z],
        [b[0] + ux + nx, b[1] + uy + ny, z],
        [a[0] - ux + nx, a[1] - uy + ny, z],
    ];
    face(canvas, cam, &quad, [0.0, 0.0, 1.0], c);
}

/// A hexagonal prism of radius `r` from `a` to `b`, with its caps.
fn prism(a: V3, b: V3, r: f32, c: Rgb, out: &mut impl FnMut(&[V3], V3, Rgb)) {
    const SIDES: usize = 6;
    let axis = sub(b, a);
    if !(dot(axis, axis) > 1e-12) {
        return;
    }
    let u = normalize(axis);
    let helper = if u[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let e1 = normalize(cross(u, helper));
    let e2 = cross(u, e1);
    let dir = |k: usize| {
        let t = k as f32 * std::f32::consts::TAU / SIDES as f32;
        add(scale(e1, t.cos()), scale(e2, t.sin()))
    };
    let mut cap_a = [[0f32; 3]; SIDES];
    let mut cap_b = [[0f32; 3]; SIDES];
    for k in 0..SIDES {
        let d = dir(k);
        cap_a[SIDES - 1 - k] = add(a, scale(d, r));
        cap_b[k] = add(b, scale(d, r));
    }
    for k in 0..SIDES {
        let (d0, d1) = (dir(k), dir(k + 1));
        let n = normalize(add(d0, d1));
        let quad = [
            add(a, scale(d0, r)),
            add(a, scale(d1, r)),
            add(b, scale(d1, r)),
            add(b, scale(d0, r)),
        ];
        out(&quad, n, c);
    }
    out(&cap_a, scale(u, -1.0), c);
    out(&cap_b, u, c);
}

/// A ball of radius `r` at `p` (8 longitudes x 4 latitudes).
fn ball(p: V3, r: f32, c: Rgb, out: &mut impl FnMut(&[V3], V3, Rgb)) {
    const LON: usize = 8;
    const LAT: usize = 4;
    let at = |i: usize, j: usize| {
        let th = i as f32 * std::f32::consts::TAU / LON as f32;
        let ph = -std::f32::consts::FRAC_PI_2 + j as f32 * std::f32::consts::PI / LAT as f32;
        [ph.cos() * th.cos(), ph.cos() * th.sin(), ph.sin()]
    };
    for j in 0..LAT {
        for i in 0..LON {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            let n = normalize(add(add(q[0], q[1]), add(q[2], q[3])));
            let pts = q.map(|d| add(p, scale(d, r)));
            // At the poles two corners coincide: the quad is a triangle.
            if j == 0 {
                out(&[pts[0], pts[2], pts[3]], n, c);
            } else if j + 1 == LAT {
                out(&[pts[0], pts[1], pts[2]], n, c);
            } else {
                out(&pts, n, c);
            }
        }
    }
}

/// Every face of the robot in `snapshot`: the body with a head marking its
/// front, the links, and the feet (green in stance, white in swing); the body turns magenta once the
/// episode has fallen.
fn robot_faces(
    snapshot: &RobotSnapshot,
    geom: &crate::robot::RobotGeometry,
    out: &mut impl FnMut(&[V3], V3, Rgb),
) {
    let centre = snapshot.body_translation;
    let axes = [
        snapshot.rotate([1.0, 0.0, 0.0]),
        snapshot.rotate([0.0, 1.0, 0.0]),
        snapshot.rotate([0.0, 0.0, 1.0]),
    ];
    let [sx, sy, sz] = geom.body_size.map(|v| v as f32);
    let body = if snapshot.fell { BODY_FALLEN } else { BODY };
    box_faces(centre, axes, [sx / 2.0, sy / 2.0, sz / 2.0], body, out);
    let head = add(
        centre,
        add(scale(axes[0], sx / 2.0 + 0.025), scale(axes[2], sz * 0.15)),
    );
    box_faces(head, axes, [0.025, sy * 0.25, sz * 0.3], HEAD, out);
    let foot_r = geom.foot_radius as f32 * FOOT_DRAW_SCALE;
    for (i, leg) in snapshot.links.iter().enumerate() {
        let colours = if i < 3 { LINKS_RIGHT } else { LINKS_LEFT };
        for (k, [a, b]) in leg.iter().enumerate() {
            prism(*a, *b, LINK_DRAW_RADIUS_M, colours[k], out);
        }
        let foot_col = if snapshot.stance[i] {
            FOOT_STANCE
        } else {
            FOOT_SWING
        };
        ball(leg[2][1], foot_r, foot_col, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EpisodeConfig;
    use crate::params::Gait;

    #[test]
    fn sizes_out_of_range_name_the_field() {
        let bad = RenderConfig {
            width: 8,
            ..RenderConfig::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("width"));
        let bad = RenderConfig {
            height: 5000,
            ..RenderConfig::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("height"));
        assert!(check_fps(0.0)
            .unwrap_err()
            .to_string()
            .contains("render_fps"));
        assert!(check_fps(f64::NAN).is_err());
        assert!(check_fps(30.0).is_ok());
    }

    /// The body's orange covers the image centre region in every camera, and the picture is
    /// not the empty scene.
    #[test]
    fn every_camera_shows_the_body() {
        let (mut ep, _) = Episode::reset(0, &EpisodeConfig::default()).unwrap();
        ep.step(&Gait::Tripod.default_params().expand()).unwrap();
        let snap = ep.snapshot();
        for camera in [CameraKind::Chase, CameraKind::Side, CameraKind::Top] {
            let mut r = Renderer::new(RenderConfig {
                width: 160,
                height: 120,
                camera,
            })
            .unwrap();
            let img = r.render(&ep, &snap).to_vec();
            assert_eq!(img.len(), 160 * 120 * 3);
            let orange = img
                .chunks(3)
                .filter(|p| p[0] > 150 && p[1] > 60 && p[1] < 160 && p[2] < 70)
                .count();
            assert!(orange > 40, "{camera:?}: {orange} body pixels");
        }
    }
}
