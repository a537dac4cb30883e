//! The software rasteriser: a colour image, a depth buffer and a mask, flat-shaded convex
//! polygons clipped at the near plane, the ground plane shaded per pixel.

use super::camera::{add, scale, Camera, NEAR_M, V3};

/// An RGB colour, components in `[0, 1]`.
pub type Rgb = [f32; 3];

/// Sky colour at the horizon and at the top of the image.
const SKY_LOW: Rgb = [0.86, 0.89, 0.93];
const SKY_HIGH: Rgb = [0.62, 0.72, 0.86];
/// The ground's two checker tones (0.5 m squares).
const GROUND_A: Rgb = [0.93, 0.93, 0.91];
const GROUND_B: Rgb = [0.87, 0.87, 0.85];
/// Side of a ground checker square (m).
const CHECKER_M: f32 = 0.5;
/// Fog: none nearer than `FOG_START_M` along the view axis, full at `FOG_START_M + FOG_SPAN_M`.
const FOG_START_M: f32 = 6.0;
const FOG_SPAN_M: f32 = 14.0;
/// What the shadow mask multiplies the colour by.
const SHADOW_FACTOR: f32 = 0.62;

/// Where a polygon goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Target {
    /// The colour image and the depth buffer, with this colour.
    Color([u8; 3]),
    /// The shadow mask only (depth tested, not written).
    Mask,
}

/// The images one frame is drawn into.
#[derive(Debug, Clone)]
pub(crate) struct Canvas {
    pub width: usize,
    pub height: usize,
    /// Row-major RGB8, `height * width * 3`.
    pub rgb: Vec<u8>,
    /// Depth keys (greater is nearer, [`Camera::to_screen`]).
    depth: Vec<f32>,
    mask: Vec<bool>,
}

fn fog(depth: f32) -> f32 {
    ((depth - FOG_START_M) / FOG_SPAN_M).clamp(0.0, 1.0)
}

/// The linear mix `a + (b - a) t` of two colours (the one colour mix of the renderer).
pub(crate) fn mix(a: Rgb, b: Rgb, t: f32) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// A colour as RGB8.
pub(crate) fn to_u8(c: Rgb) -> [u8; 3] {
    c.map(|x| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
}

/// The colour of a surface of base colour `c` at view depth `depth` with brightness `shade`.
pub(crate) fn shaded(c: Rgb, shade: f32, depth: f32) -> [u8; 3] {
    to_u8(mix(c.map(|x| x * shade), SKY_LOW, fog(depth)))
}

impl Canvas {
    /// A canvas of `width` x `height` pixels.
    pub fn new(width: usize, height: usize) -> Canvas {
        let n = width * height;
        Canvas {
            width,
            height,
            rgb: vec![0; n * 3],
            depth: vec![f32::NEG_INFINITY; n],
            mask: vec![false; n],
        }
    }

    /// Fills every pixel with the ground plane `z = 0` (checker, fogged with distance) or the
    /// sky, and sets the depth buffer to the ground's depth (the sky's is minus infinity).
    pub fn clear_with_ground(&mut self, cam: &Camera) {
        for py in 0..self.height {
            for px in 0..self.width {
                let i = py * self.width + px;
                let (o, d) = cam.ray(px as f32 + 0.5, py as f32 + 0.5);
                let (c, key) = if d[2] < -1e-6 {
                    // The ray's component along the view axis is 1: `t` is the view depth.
                    let t = -o[2] / d[2];
                    let hit = add(o, scale(d, t));
                    let cell =
                        (hit[0] / CHECKER_M).floor() as i64 + (hit[1] / CHECKER_M).floor() as i64;
                    let base = if cell & 1 == 0 { GROUND_A } else { GROUND_B };
                    (mix(base, SKY_LOW, fog(cam.fog_depth(t))), cam.depth_key(t))
                } else {
                    let up =
                        (d[2] / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()).clamp(0.0, 1.0);
                    (mix(SKY_LOW, SKY_HIGH, up.sqrt()), f32::NEG_INFINITY)
                };
                self.rgb[i * 3..i * 3 + 3].copy_from_slice(&to_u8(c));
                self.depth[i] = key;
                self.mask[i] = false;
            }
        }
    }

    /// Darkens every masked pixel (the shadow) and clears the mask.
    pub fn apply_shadow(&mut self) {
        for (i, m) in self.mask.iter_mut().enumerate() {
            if *m {
                for c in &mut self.rgb[i * 3..i * 3 + 3] {
                    *c = (*c as f32 * SHADOW_FACTOR) as u8;
                }
                *m = false;
            }
        }
    }

    /// Draws a convex polygon of world points (at most 8), clipped at the near plane.
    pub fn polygon(&mut self, cam: &Camera, pts: &[V3], target: Target) {
        debug_assert!(pts.len() >= 3 && pts.len() <= 8);
        let mut view = [[0f32; 3]; 8];
        for (v, p) in view.iter_mut().zip(pts) {
            *v = cam.to_view(*p);
        }
        let n = pts.len();
        let mut clipped = [[0f32; 3]; 9];
        let m = if cam.is_perspective() {
            clip_near(&view[..n], &mut clipped)
        } else {
            clipped[..n].copy_from_slice(&view[..n]);
            n
        };
        if m < 3 {
            return;
        }
        let mut screen = [[0f32; 3]; 9];
        for k in 0..m {
            screen[k] = cam.to_screen(clipped[k]);
        }
        for k in 1..m - 1 {
            self.triangle(screen[0], screen[k], screen[k + 1], target);
        }
    }

    /// Rasterises one screen-space triangle `(x, y, depth key)` with a depth test.
    fn triangle(&mut self, a: [f32; 3], b: [f32; 3], c: [f32; 3], target: Target) {
        let area = edge(a, b, c[0], c[1]);
        if !(area.abs() > 1e-9) {
            return;
        }
        let inv = 1.0 / area;
        let (w, h) = (self.width as f32, self.height as f32);
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0);
        let x1 = a[0].max(b[0]).max(c[0]).ceil().min(w - 1.0);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0);
        let y1 = a[1].max(b[1]).max(c[1]).ceil().min(h - 1.0);
        if !(x0 <= x1 && y0 <= y1) {
            return;
        }
        let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
        for py in y0..=y1 {
            let fy = py as f32 + 0.5;
            let row = py * self.width;
            for px in x0..=x1 {
                let fx = px as f32 + 0.5;
                let l0 = edge(b, c, fx, fy) * inv;
                let l1 = edge(c, a, fx, fy) * inv;
                let l2 = 1.0 - l0 - l1;
                if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                    continue;
                }
                let key = l0 * a[2] + l1 * b[2] + l2 * c[2];
                let i = row + px;
                if key > self.depth[i] {
                    match target {
                        Target::Color(rgb) => {
                            self.depth[i] = key;
                            self.rgb[i * 3..i * 3 + 3].copy_from_slice(&rgb);
                        }
                        Target::Mask => self.mask[i] = true,
                    }
                }
            }
        }
    }
}

/// Twice the signed area of `(a, b, p)`.
fn edge(a: [f32; 3], b: [f32; 3], px: f32, py: f32) -> f32 {
    (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
}

/// Clips a convex polygon in view coordinates to `depth >= NEAR_M` (Sutherland-Hodgman);
/// returns the number of points written to `out`.
fn clip_near(poly: &[V3], out: &mut [V3; 9]) -> usize {
    let mut m = 0;
    for k in 0..poly.len() {
        let p = poly[k];
        let q = poly[(k + 1) % poly.len()];
        let (pin, qin) = (p[2] >= NEAR_M, q[2] >= NEAR_M);
        if pin {
            out[m] = p;
            m += 1;
        }
        if pin != qin && m < out.len() {
            let t = (NEAR_M - p[2]) / (q[2] - p[2]);
            out[m] = [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t, NEAR_M];
            m += 1;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::camera::CameraKind;
    use super::*;

    #[test]
    fn a_nearer_polygon_hides_a_farther_one_whatever_the_order() {
        let cam = Camera::follow(CameraKind::Top, [0.0, 0.0, 0.0], 0.0, 64, 64);
        let square = |z: f32| {
            [
                [-0.5, -0.5, z],
                [0.5, -0.5, z],
                [0.5, 0.5, z],
                [-0.5, 0.5, z],
            ]
        };
        for order in [[0.1f32, 0.3], [0.3, 0.1]] {
            let mut c = Canvas::new(64, 64);
            c.clear_with_ground(&cam);
            for z in order {
                // The higher square is nearer the top camera: blue; the lower one red.
                let col = if z > 0.2 { [0, 0, 255] } else { [255, 0, 0] };
                c.polygon(&cam, &square(z), Target::Color(col));
            }
            let centre = (32 * 64 + 32) * 3;
            assert_eq!(&c.rgb[centre..centre + 3], &[0, 0, 255], "{order:?}");
        }
    }

    #[test]
    fn a_polygon_behind_the_eye_is_clipped_not_drawn_inverted() {
        let cam = Camera::follow(CameraKind::Chase, [0.0, 0.0, 0.2], 0.0, 64, 64);
        let mut c = Canvas::new(64, 64);
        c.clear_with_ground(&cam);
        let before = c.rgb.clone();
        // A square 5 m behind the camera.
        let b = add(cam.eye, scale(cam.forward, -5.0));
        let sq = [
            add(b, [0.0, -1.0, -1.0]),
            add(b, [0.0, 1.0, -1.0]),
            add(b, [0.0, 1.0, 1.0]),
            add(b, [0.0, -1.0, 1.0]),
        ];
        c.polygon(&cam, &sq, Target::Color([255, 0, 0]));
        assert_eq!(c.rgb, before);
    }
}
