//! Paths and scoring (docs/design.md section 5): the curvature vector field and its line-integral
//! fitness, polyline paths with their guiding field, cross-track error, and Pure Pursuit.
//!
//! Planar coordinates `(x, y)` in metres, `y` to the left of the start heading `+x`. A positive
//! curvature turns left. Geometry uses nalgebra's `Vector2<f64>`.

use rapier3d::na::Vector2;
use serde::{Deserialize, Serialize};

use crate::cpg::wrap_pi;
use crate::error::ConfigError;

/// A planar point or vector.
pub type V2 = Vector2<f64>;

/// The guiding field of a constant curvature `c` for a robot starting at the origin heading `+x`:
/// `phi_c(x, y) = y - (c/2)(x^2 + y^2)` (the `x` axis for `c = 0`, else the circle of radius
/// `1/c` centred at `(0, 1/c)`), `chi = E grad(phi) - k_e phi grad(phi)` with
/// `E = [[0, 1], [-1, 0]]`, and `F = chi / |chi|`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvatureField {
    /// Commanded curvature `c` (1/m).
    pub c: f64,
    /// Convergence gain `k_e` (1/m).
    pub k_e: f64,
}

impl CurvatureField {
    /// `phi_c(p)`.
    pub fn phi(&self, p: V2) -> f64 {
        p.y - 0.5 * self.c * (p.x * p.x + p.y * p.y)
    }

    /// `grad phi_c(p) = (-c x, 1 - c y)`.
    pub fn grad(&self, p: V2) -> V2 {
        V2::new(-self.c * p.x, 1.0 - self.c * p.y)
    }

    /// The unit field `F(p)`; zero where `chi` vanishes (the circle's centre).
    pub fn direction(&self, p: V2) -> V2 {
        let g = self.grad(p);
        let chi = V2::new(g.y, -g.x) - self.k_e * self.phi(p) * g;
        let n = chi.norm();
        if n < 1e-12 {
            V2::zeros()
        } else {
            chi / n
        }
    }
}

/// A polyline path with cumulative arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    points: Vec<V2>,
    cum: Vec<f64>,
}

/// The closest point of a path to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the closest point.
    pub s: f64,
    /// The closest point.
    pub point: V2,
    /// Unit tangent of the path there.
    pub tangent: V2,
    /// Signed distance from the path to the query point, positive to the left.
    pub signed_distance: f64,
}

/// Most waypoints a path may have (bounds the cost of building and tracking it).
pub const MAX_WAYPOINTS: usize = 10_000;
/// Largest `|x|`, `|y|` (m) of a waypoint: the robot starts at the origin, and the terrain's
/// arena is bounded by the same 200 m.
pub const MAX_WAYPOINT_COORDINATE_M: f64 = 200.0;
/// Longest path (m): at the robot's 0.1 m/s about 3 h of simulated walking, so an episode's
/// time limit stays bounded.
pub const MAX_PATH_LENGTH_M: f64 = 1000.0;

impl Polyline {
    /// Builds a path from waypoints: 2 to [`MAX_WAYPOINTS`] points, each coordinate finite and
    /// within [`MAX_WAYPOINT_COORDINATE_M`] of the origin, a positive length of at most
    /// [`MAX_PATH_LENGTH_M`]; repeated consecutive points are dropped.
    pub fn new(waypoints: &[[f64; 2]]) -> Result<Polyline, ConfigError> {
        if waypoints.len() < 2 || waypoints.len() > MAX_WAYPOINTS {
            return Err(ConfigError::invalid(
                "waypoints",
                format!(
                    "a path needs at least 2 and at most {MAX_WAYPOINTS} points, got {}",
                    waypoints.len()
                ),
            ));
        }
        let mut points: Vec<V2> = Vec::with_capacity(waypoints.len());
        for (i, w) in waypoints.iter().enumerate() {
            if !w[0].is_finite() || !w[1].is_finite() {
                return Err(ConfigError::invalid(
                    &format!("waypoints[{i}]"),
                    format!(
                        "coordinates must be finite numbers, got [{}, {}]",
                        w[0], w[1]
                    ),
                ));
            }
            let m = MAX_WAYPOINT_COORDINATE_M;
            if w[0].abs() > m || w[1].abs() > m {
                return Err(ConfigError::invalid(
                    &format!("waypoints[{i}]"),
                    format!(
                        "coordinates must lie in [-{m}, {m}] m, got [{}, {}]",
                        w[0], w[1]
                    ),
                ));
            }
            let p = V2::new(w[0], w[1]);
            if points.last().is_none_or(|q| (p - q).norm() > 1e-9) {
                points.push(p);
            }
        }
        if points.len() < 2 {
            return Err(ConfigError::invalid(
                "waypoints",
                "all points coincide: the path has zero length",
            ));
        }
        let mut cum = vec![0.0; points.len()];
        for i in 1..points.len() {
            cum[i] = cum[i - 1] + (points[i] - points[i - 1]).norm();
        }
        let length = cum[cum.len() - 1];
        if length > MAX_PATH_LENGTH_M {
            return Err(ConfigError::invalid(
                "waypoints",
                format!("the path is {length:.1} m long; at most {MAX_PATH_LENGTH_M} m"),
            ));
        }
        Ok(Polyline { points, cum })
    }

    /// The path of constant curvature `c` from the origin heading `+x`, `length` metres long,
    /// sampled every `spacing` metres (a straight line for `c = 0`).
    pub fn arc(c: f64, length: f64, spacing: f64) -> Polyline {
        let n = (length / spacing).ceil().max(1.0) as usize;
        let pts: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let s = length * i as f64 / n as f64;
                if c.abs() < 1e-9 {
                    [s, 0.0]
                } else {
                    let th = c * s;
                    [th.sin() / c, (1.0 - th.cos()) / c]
                }
            })
            .collect();
        Polyline::new(&pts).expect("an arc has positive length")
    }

    /// The waypoints (after dropping repeats).
    pub fn points(&self) -> &[V2] {
        &self.points
    }

    /// Total arc length.
    pub fn length(&self) -> f64 {
        *self.cum.last().unwrap()
    }

    /// The end point.
    pub fn end(&self) -> V2 {
        *self.points.last().unwrap()
    }

    fn segment(&self, i: usize) -> (V2, V2, f64) {
        let a = self.points[i];
        let b = self.points[i + 1];
        (a, b, self.cum[i + 1] - self.cum[i])
    }

    /// Closest point of the path to `p` among arc lengths in `[s_lo, s_hi]`.
    pub fn project_window(&self, p: V2, s_lo: f64, s_hi: f64) -> Projection {
        let s_lo = s_lo.max(0.0);
        let s_hi = s_hi.min(self.length()).max(s_lo);
        let mut best: Option<(f64, Projection)> = None;
        let start = self.cum.partition_point(|&c| c <= s_lo).saturating_sub(1);
        for i in start..self.points.len() - 1 {
            if self.cum[i] > s_hi {
                break;
            }
            let (a, b, len) = self.segment(i);
            let t = b - a;
            let u = ((p - a).dot(&t) / (len * len)).clamp(0.0, 1.0);
            let s = (self.cum[i] + u * len).clamp(s_lo, s_hi);
            let u = (s - self.cum[i]) / len;
            let q = a + t * u;
            let d2 = (p - q).norm_squared();
            if best.as_ref().is_none_or(|(bd, _)| d2 < *bd) {
                let tan = t / len;
                let cross = tan.x * (p.y - q.y) - tan.y * (p.x - q.x);
                let dist = d2.sqrt();
                best = Some((
                    d2,
                    Projection {
                        s,
                        point: q,
                        tangent: tan,
                        signed_distance: if cross >= 0.0 { dist } else { -dist },
                    },
                ));
            }
        }
        best.expect("a path has at least one segment").1
    }

    /// Closest point over the whole path.
    pub fn project(&self, p: V2) -> Projection {
        self.project_window(p, 0.0, self.length())
    }

    /// Point at arc length `s` (clamped to the path).
    pub fn point_at(&self, s: f64) -> V2 {
        let s = s.clamp(0.0, self.length());
        let i = self
            .cum
            .partition_point(|&c| c <= s)
            .saturating_sub(1)
            .min(self.points.len() - 2);
        let (a, b, len) = self.segment(i);
        a + (b - a) * ((s - self.cum[i]) / len)
    }

    /// The guiding field of the path at `p` given its projection: the same construction as
    /// [`CurvatureField`] with `phi` = signed distance (left positive) and the path tangent:
    /// `chi = t - k_e phi n_left`, `F = chi / |chi|`.
    pub fn direction(&self, proj: &Projection, k_e: f64) -> V2 {
        let t = proj.tangent;
        let n_left = V2::new(-t.y, t.x);
        let chi = t - k_e * proj.signed_distance * n_left;
        chi / chi.norm().max(1e-12)
    }

    /// Pure Pursuit (docs/design.md section 5): the goal point on the path `lookahead` ahead of the
    /// body (the first point beyond arc length `s_from` at that distance from `p`; the end point
    /// when the end is nearer), in the robot frame `(x_l, y_l)`, and the curvature
    /// `2 y_l / d^2` with `d` the goal distance (`d = L` except near the end).
    pub fn pure_pursuit(&self, p: V2, yaw: f64, s_from: f64, lookahead: f64) -> PurePursuit {
        let mut goal = self.end();
        let start = self.cum.partition_point(|&c| c <= s_from).saturating_sub(1);
        'outer: for i in start..self.points.len() - 1 {
            let (a, b, len) = self.segment(i);
            let d = (b - a) / len;
            // Solve |a + d t - p| = L for t in [t0, len].
            let t0 = (s_from - self.cum[i]).clamp(0.0, len);
            let f = a - p;
            let bq = f.dot(&d);
            let cq = f.norm_squared() - lookahead * lookahead;
            let disc = bq * bq - cq;
            if disc >= 0.0 {
                let t = -bq + disc.sqrt();
                if t >= t0 && t <= len {
                    goal = a + d * t;
                    break 'outer;
                }
            }
        }
        let (s, c) = yaw.sin_cos();
        let rel = goal - p;
        let xl = c * rel.x + s * rel.y;
        let yl = -s * rel.x + c * rel.y;
        let d2 = (xl * xl + yl * yl).max(1e-6);
        PurePursuit {
            goal,
            goal_body: [xl, yl],
            curvature: 2.0 * yl / d2,
        }
    }
}

/// Result of a Pure Pursuit query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PurePursuit {
    /// Goal point (world).
    pub goal: V2,
    /// Goal point in the robot frame `(x_l, y_l)`.
    pub goal_body: [f64; 2],
    /// Commanded curvature `2 y_l / d^2` (1/m, positive = left).
    pub curvature: f64,
}

/// Tracks progress along a path so that the closest point moves forward monotonically and does
/// not jump between laps of a self-overlapping path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTracker {
    /// Current arc length.
    pub s: f64,
}

impl PathTracker {
    /// How far back (m) the closest-point search may go from the current progress.
    pub const BACK: f64 = 0.5;
    /// How far ahead (m) the closest-point search may go.
    pub const AHEAD: f64 = 2.0;

    /// The closest point of `path` to `p` within the search window around the progress,
    /// leaving the progress as it is.
    pub fn project(&self, path: &Polyline, p: V2) -> Projection {
        path.project_window(p, self.s - Self::BACK, self.s + Self::AHEAD)
    }

    /// Updates the progress from the robot position and returns the projection.
    pub fn update(&mut self, path: &Polyline, p: V2) -> Projection {
        let proj = self.project(path, p);
        self.s = self.s.max(proj.s);
        proj
    }
}

/// Heading error: path tangent direction minus body yaw, wrapped into `(-pi, pi]`.
pub fn heading_error(tangent: V2, yaw: f64) -> f64 {
    wrap_pi(tangent.y.atan2(tangent.x) - yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curvature_field_is_unit_on_the_path_and_flows_plus_x_at_the_origin() {
        for c in [0.0, 0.2, 0.286, 0.4, 1.0, -0.5] {
            let f = CurvatureField { c, k_e: 1.0 };
            let o = f.direction(V2::zeros());
            assert!((o - V2::new(1.0, 0.0)).norm() < 1e-12, "c = {c}: {o}");
            let path = Polyline::arc(c, 5.0, 0.01);
            for s in [0.5, 1.0, 2.5, 4.0] {
                let p = path.point_at(s);
                assert!(f.phi(p).abs() < 1e-3);
                let dir = f.direction(p);
                assert!((dir.norm() - 1.0).abs() < 1e-9);
                // On the path the field is the path's tangent.
                let th = c * s;
                let tan = V2::new(th.cos(), th.sin());
                assert!((dir - tan).norm() < 1e-2, "c = {c} s = {s}");
            }
            // Off the path, the field points back toward it.
            if c == 0.0 {
                assert!(f.direction(V2::new(1.0, 0.5)).y < 0.0);
                assert!(f.direction(V2::new(1.0, -0.5)).y > 0.0);
            }
        }
    }

    #[test]
    fn cross_track_and_projection_on_known_geometry() {
        let path = Polyline::new(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]).unwrap();
        assert!((path.length() - 4.0).abs() < 1e-12);
        let pr = path.project(V2::new(1.0, 0.3));
        assert!((pr.signed_distance - 0.3).abs() < 1e-12 && (pr.s - 1.0).abs() < 1e-12);
        let pr = path.project(V2::new(1.0, -0.4));
        assert!((pr.signed_distance + 0.4).abs() < 1e-12);
        // Right of the second segment (heading +y), x > 2.
        let pr = path.project(V2::new(2.5, 1.0));
        assert!((pr.signed_distance + 0.5).abs() < 1e-12 && (pr.s - 3.0).abs() < 1e-12);
        // The polyline field points back to the path and along it on it.
        let f = path.direction(&path.project(V2::new(1.0, 0.0)), 1.0);
        assert!((f - V2::new(1.0, 0.0)).norm() < 1e-12);
        assert!(path.direction(&path.project(V2::new(1.0, 1.0)), 1.0).y < 0.0);
        // Errors for bad input.
        assert!(Polyline::new(&[[0.0, 0.0]]).is_err());
        assert!(Polyline::new(&[[0.0, 0.0], [f64::NAN, 1.0]])
            .unwrap_err()
            .to_string()
            .contains("waypoints[1]"));
        assert!(Polyline::new(&[[1.0, 1.0], [1.0, 1.0]]).is_err());
    }

    #[test]
    fn pure_pursuit_on_known_geometry() {
        let path = Polyline::new(&[[0.0, 0.0], [10.0, 0.0]]).unwrap();
        // On the line heading +x: goal 1 m ahead, zero curvature.
        let pp = path.pure_pursuit(V2::zeros(), 0.0, 0.0, 1.0);
        assert!((pp.goal - V2::new(1.0, 0.0)).norm() < 1e-12 && pp.curvature.abs() < 1e-12);
        // 0.6 m to the right of the line: goal at x = 0.8, y_l = 0.6, curvature 2 * 0.6 / 1.
        let pp = path.pure_pursuit(V2::new(0.0, -0.6), 0.0, 0.0, 1.0);
        assert!((pp.goal - V2::new(0.8, 0.0)).norm() < 1e-12, "{}", pp.goal);
        assert!((pp.curvature - 1.2).abs() < 1e-12);
        // Heading +y on the line: the goal is to the right, negative curvature.
        let pp = path.pure_pursuit(V2::zeros(), std::f64::consts::FRAC_PI_2, 0.0, 1.0);
        assert!((pp.curvature + 2.0).abs() < 1e-9, "{}", pp.curvature);
        // A circle of radius R: on it, heading along it, Pure Pursuit gives 1/R.
        let arc = Polyline::arc(0.5, 6.0, 0.001);
        let pp = arc.pure_pursuit(V2::zeros(), 0.0, 0.0, 1.0);
        assert!((pp.curvature - 0.5).abs() < 1e-3, "{}", pp.curvature);
        // Near the end the goal is the end point.
        let pp = path.pure_pursuit(V2::new(9.5, 0.0), 0.0, 9.5, 1.0);
        assert!((pp.goal - V2::new(10.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn tracker_follows_laps_without_jumping() {
        let arc = Polyline::arc(1.0, 20.0, 0.05); // ~3 laps of a unit circle
        let mut tr = PathTracker { s: 0.0 };
        for k in 0..=150 {
            let s = k as f64 * 0.1;
            tr.update(&arc, arc.point_at(s));
            assert!((tr.s - s).abs() < 0.06, "s = {s}, tracked {}", tr.s);
        }
    }
}

/// Waypoints of a path made of straight segments and constant-curvature arcs, from the origin
/// heading `+x`, sampled every `spacing` metres. Each segment is `(curvature, length)`
/// (curvature 0 = straight).
pub fn waypoints_from_segments(segments: &[(f64, f64)], spacing: f64) -> Vec<[f64; 2]> {
    let mut pts = vec![[0.0, 0.0]];
    let (mut x, mut y, mut th) = (0.0_f64, 0.0_f64, 0.0_f64);
    for &(c, len) in segments {
        let n = (len / spacing).ceil().max(1.0) as usize;
        let ds = len / n as f64;
        for _ in 0..n {
            if c.abs() < 1e-12 {
                x += ds * th.cos();
                y += ds * th.sin();
            } else {
                let th2 = th + c * ds;
                x += (th2.sin() - th.sin()) / c;
                y -= (th2.cos() - th.cos()) / c;
                th = th2;
            }
            pts.push([x, y]);
        }
    }
    pts
}

/// Number of evaluation paths shipped in `env/data/paths.json`.
pub const NUM_EVALUATION_PATHS: usize = 3;

/// Waypoints of evaluation path `n` (1-based, `1..=3`), built from `env/data/paths.json`
/// (embedded at compile time; shapes documented there).
pub fn evaluation_path(n: usize) -> Result<Vec<[f64; 2]>, ConfigError> {
    if n == 0 || n > NUM_EVALUATION_PATHS {
        return Err(ConfigError::OutOfRange {
            field: "path".into(),
            value: n as f64,
            allowed: format!("1..={NUM_EVALUATION_PATHS}"),
        });
    }
    let data: serde_json::Value = serde_json::from_str(include_str!("../data/paths.json"))
        .expect("embedded paths.json parses");
    let segs: Vec<(f64, f64)> = data["paths"][n - 1]["segments"]
        .as_array()
        .expect("segments")
        .iter()
        .map(|s| {
            let kind = s[0].as_str().expect("segment kind");
            if kind == "straight" {
                (0.0, s[1].as_f64().expect("length"))
            } else {
                (
                    s[1].as_f64().expect("curvature"),
                    s[2].as_f64().expect("length"),
                )
            }
        })
        .collect();
    Ok(waypoints_from_segments(&segs, 0.05))
}

/// A random smooth path for training: from the origin heading `+x`, 3 to 5 segments, each a
/// straight or an arc with curvature in `[-0.8, 0.8]` 1/m (total turn per arc at most 90 deg),
/// 1.5 to 3.5 m long. Same seed, same path.
pub fn random_path(seed: u64) -> Vec<[f64; 2]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x9a7b_1c2d_3e4f_5061);
    let n = rng.random_range(3..=5);
    let mut segs = vec![(0.0, 1.0)];
    for _ in 0..n {
        let len: f64 = rng.random_range(1.5..3.5);
        let c: f64 = if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(-0.8..0.8)
        };
        let c = c.clamp(
            -std::f64::consts::FRAC_PI_2 / len,
            std::f64::consts::FRAC_PI_2 / len,
        );
        segs.push((c, len));
    }
    waypoints_from_segments(&segs, 0.05)
}

#[cfg(test)]
mod path_set_tests {
    use super::*;

    #[test]
    fn evaluation_paths_have_left_and_right_turns_and_a_tight_curve() {
        let mut left = false;
        let mut right = false;
        let mut max_c: f64 = 0.0;
        for n in 1..=3 {
            let w = evaluation_path(n).unwrap();
            let p = Polyline::new(&w).unwrap();
            assert!(p.length() > 6.0, "path {n} length {}", p.length());
            for t in w.windows(3) {
                let a = V2::new(t[1][0] - t[0][0], t[1][1] - t[0][1]);
                let b = V2::new(t[2][0] - t[1][0], t[2][1] - t[1][1]);
                let turn = (a.x * b.y - a.y * b.x).atan2(a.dot(&b));
                let c = turn / b.norm();
                left |= c > 0.1;
                right |= c < -0.1;
                max_c = max_c.max(c.abs());
            }
        }
        assert!(
            left && right && max_c >= 0.5,
            "left {left} right {right} max curvature {max_c}"
        );
        assert!(evaluation_path(0).is_err() && evaluation_path(4).is_err());
    }

    #[test]
    fn random_paths_are_seeded() {
        assert_eq!(random_path(3), random_path(3));
        assert_ne!(random_path(3), random_path(4));
        assert!(Polyline::new(&random_path(5)).unwrap().length() > 5.0);
    }

    #[test]
    fn segments_make_exact_arcs() {
        let w = waypoints_from_segments(&[(0.5, 2.0 * std::f64::consts::PI)], 0.01);
        let end = w.last().unwrap();
        // Half a circle of radius 2 (turn c * L = pi): ends at (0, 4).
        assert!(
            (end[0]).abs() < 1e-9 && (end[1] - 4.0).abs() < 1e-9,
            "{end:?}"
        );
    }
}
