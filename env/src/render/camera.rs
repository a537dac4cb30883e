//! Cameras that follow the robot, and the projection of world points onto the image.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Where the camera looks from. Every kind follows the body's position; `chase` and `side`
/// also turn with its heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraKind {
    /// Behind the robot, above and a little to its left, looking at the body (perspective,
    /// 45 degrees vertical field of view): the gait and the terrain ahead.
    #[default]
    Chase,
    /// Beside the robot on its left, at body height (perspective): step height, body height
    /// and tilt.
    Side,
    /// Straight down, world `x` to the right and `y` up (orthographic, 5 m across the smaller
    /// image side): the map of terrain, path and trail.
    Top,
}

impl CameraKind {
    /// Every kind, by name.
    pub const NAMES: [&'static str; 3] = ["chase", "side", "top"];

    /// Parses `chase`, `side` or `top`.
    pub fn parse(s: &str) -> Result<CameraKind, ConfigError> {
        match s {
            "chase" => Ok(CameraKind::Chase),
            "side" => Ok(CameraKind::Side),
            "top" => Ok(CameraKind::Top),
            _ => Err(ConfigError::invalid(
                "camera",
                format!("must be one of chase, side, top, got {s:?}"),
            )),
        }
    }

    /// The kind's name.
    pub fn name(self) -> &'static str {
        match self {
            CameraKind::Chase => "chase",
            CameraKind::Side => "side",
            CameraKind::Top => "top",
        }
    }
}

/// 3-vector helpers (f32, world frame).
pub(crate) type V3 = [f32; 3];

pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn normalize(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}

/// How view coordinates reach the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Projection {
    /// Pinhole: pixels per unit of `x / depth`.
    Perspective { focal_px: f32 },
    /// Parallel: pixels per metre.
    Orthographic { px_per_m: f32 },
}

/// A placed camera: eye, orthonormal view axes, projection and image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub(crate) eye: V3,
    pub(crate) right: V3,
    pub(crate) up: V3,
    pub(crate) forward: V3,
    pub(crate) projection: Projection,
    pub(crate) width: usize,
    pub(crate) height: usize,
}

/// Points nearer than this to a perspective eye (m, along the view axis) are clipped.
pub(crate) const NEAR_M: f32 = 0.05;

impl Camera {
    /// The camera of `kind` following a body at `target` (m) with heading `yaw` (rad), for an
    /// image of `width` x `height` pixels.
    pub fn follow(kind: CameraKind, target: V3, yaw: f32, width: usize, height: usize) -> Camera {
        let (s, c) = yaw.sin_cos();
        let fwd = [c, s, 0.0];
        let left = [-s, c, 0.0];
        // Perspective cameras look at a point at a fixed height near the body, so that the
        // picture does not bob with the gait and a fall shows against the ground.
        let look = [target[0], target[1], 0.12];
        let fov_y = 45f32.to_radians();
        let focal_px = (height as f32 / 2.0) / (fov_y / 2.0).tan();
        match kind {
            CameraKind::Chase => {
                let at = add(look, scale(fwd, 0.25));
                let eye = add(
                    add(sub(look, scale(fwd, 1.45)), scale(left, 0.55)),
                    [0.0, 0.0, 0.85],
                );
                Camera::look_at(eye, at, Projection::Perspective { focal_px }, width, height)
            }
            CameraKind::Side => {
                let eye = add(add(look, scale(left, 1.7)), [0.0, 0.0, 0.22]);
                Camera::look_at(
                    eye,
                    look,
                    Projection::Perspective { focal_px },
                    width,
                    height,
                )
            }
            CameraKind::Top => {
                let px_per_m = width.min(height) as f32 / 5.0;
                Camera {
                    eye: [target[0], target[1], 20.0],
                    right: [1.0, 0.0, 0.0],
                    up: [0.0, 1.0, 0.0],
                    forward: [0.0, 0.0, -1.0],
                    projection: Projection::Orthographic { px_per_m },
                    width,
                    height,
                }
            }
        }
    }

    fn look_at(eye: V3, at: V3, projection: Projection, width: usize, height: usize) -> Camera {
        let forward = normalize(sub(at, eye));
        let right = normalize(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        Camera {
            eye,
            right,
            up,
            forward,
            projection,
            width,
            height,
        }
    }

    /// A world point in view coordinates `(x right, y up, depth along the view axis)`.
    pub(crate) fn to_view(self, p: V3) -> V3 {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.forward)]
    }

    /// Whether the camera needs near-plane clipping (perspective).
    pub(crate) fn is_perspective(&self) -> bool {
        matches!(self.projection, Projection::Perspective { .. })
    }

    /// A view point (in front of the near plane for perspective) on the image: pixel `x`,
    /// pixel `y` (down) and the depth key (greater is nearer: `1 / depth` for perspective,
    /// `-depth` for orthographic, both linear across a triangle on the image).
    pub(crate) fn to_screen(self, v: V3) -> [f32; 3] {
        let (cx, cy) = (self.width as f32 / 2.0, self.height as f32 / 2.0);
        match self.projection {
            Projection::Perspective { focal_px } => {
                let inv = 1.0 / v[2];
                [cx + focal_px * v[0] * inv, cy - focal_px * v[1] * inv, inv]
            }
            Projection::Orthographic { px_per_m } => {
                [cx + px_per_m * v[0], cy - px_per_m * v[1], -v[2]]
            }
        }
    }

    /// The ray through the centre of pixel `(px, py)`: origin and (unnormalised) direction,
    /// with the direction's component along the view axis equal to 1.
    pub(crate) fn ray(&self, px: f32, py: f32) -> (V3, V3) {
        let (cx, cy) = (self.width as f32 / 2.0, self.height as f32 / 2.0);
        match self.projection {
            Projection::Perspective { focal_px } => {
                let x = (px - cx) / focal_px;
                let y = (cy - py) / focal_px;
                let dir = add(add(self.forward, scale(self.right, x)), scale(self.up, y));
                (self.eye, dir)
            }
            Projection::Orthographic { px_per_m } => {
                let x = (px - cx) / px_per_m;
                let y = (cy - py) / px_per_m;
                let o = add(add(self.eye, scale(self.right, x)), scale(self.up, y));
                (o, self.forward)
            }
        }
    }

    /// The depth key of a point at view depth `depth` (see [`Camera::to_screen`]).
    pub(crate) fn depth_key(&self, depth: f32) -> f32 {
        match self.projection {
            Projection::Perspective { .. } => 1.0 / depth,
            Projection::Orthographic { .. } => -depth,
        }
    }

    /// The distance that fogs a point at view depth `depth`: the depth itself for perspective,
    /// 0 (no fog) for orthographic.
    pub(crate) fn fog_depth(&self, depth: f32) -> f32 {
        match self.projection {
            Projection::Perspective { .. } => depth.max(0.0),
            Projection::Orthographic { .. } => 0.0,
        }
    }

    /// Whether a face at `p` with outward normal `n` faces the camera.
    pub(crate) fn faces(&self, p: V3, n: V3) -> bool {
        match self.projection {
            Projection::Perspective { .. } => dot(n, sub(self.eye, p)) > 0.0,
            Projection::Orthographic { .. } => dot(n, self.forward) < 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_near_the_image_centre() {
        for kind in [CameraKind::Chase, CameraKind::Side, CameraKind::Top] {
            let cam = Camera::follow(kind, [3.0, -2.0, 0.2], 0.7, 480, 320);
            let v = cam.to_view([3.0, -2.0, 0.12]);
            assert!(v[2] > NEAR_M, "{kind:?}: in front");
            let s = cam.to_screen(v);
            assert!(
                s[0] > 100.0 && s[0] < 380.0 && s[1] > 60.0 && s[1] < 260.0,
                "{kind:?} {s:?}"
            );
        }
    }

    #[test]
    fn a_pixel_ray_passes_through_what_projects_to_it() {
        let cam = Camera::follow(CameraKind::Chase, [0.0, 0.0, 0.2], 0.3, 480, 480);
        let p = [0.4, 0.3, 0.0];
        let s = cam.to_screen(cam.to_view(p));
        let (o, d) = cam.ray(s[0], s[1]);
        let t = -o[2] / d[2];
        let hit = add(o, scale(d, t));
        assert!(dot(sub(hit, p), sub(hit, p)).sqrt() < 1e-4, "{hit:?}");
    }

    #[test]
    fn camera_names_parse_and_bad_ones_name_the_field() {
        for n in CameraKind::NAMES {
            assert_eq!(CameraKind::parse(n).unwrap().name(), n);
        }
        assert!(CameraKind::parse("front")
            .unwrap_err()
            .to_string()
            .contains("camera"));
    }
}
