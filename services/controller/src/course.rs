//! Course following: turns a path of waypoints into the body velocity and yaw-rate command of
//! any walking variant, tick by tick, and brings the robot to a stop at the last waypoint.
//!
//! The trunk translates towards a look-ahead point on the path (a holonomic pure pursuit: a
//! legged robot can side-step, so a cross-track error is closed without turning) and turns its
//! heading to the direction of the path at that point. The speed ramps down so that the robot
//! stops at the end with the stated deceleration; from then on it trots in place.

use nalgebra::Vector3;
use serde::Deserialize;

use crate::error::ControllerError;

/// `[node.params.course]`: the path and how to walk it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CourseParams {
    /// The path, world (x, y), m, at least two points, starting where the robot stands.
    /// The orchestrator fills it from the plant's terrain scenario when it is left out.
    #[serde(default)]
    pub waypoints: Vec<[f64; 2]>,
    /// Walking speed along the path, m/s.
    #[serde(default = "default_speed")]
    pub speed: f64,
    /// Distance along the path to the point walked towards, m.
    #[serde(default = "default_lookahead")]
    pub lookahead: f64,
    /// Yaw rate per radian of heading error, 1/s.
    #[serde(default = "default_heading_gain")]
    pub heading_gain: f64,
    /// Largest commanded yaw rate, rad/s.
    #[serde(default = "default_max_yaw_rate")]
    pub max_yaw_rate: f64,
    /// Deceleration towards the end of the path, m/s^2.
    #[serde(default = "default_stop_decel")]
    pub stop_decel: f64,
    /// The course is done once the robot is this close to the end along the path, m.
    #[serde(default = "default_arrive_distance")]
    pub arrive_distance: f64,
}

fn default_speed() -> f64 {
    0.4
}
fn default_lookahead() -> f64 {
    0.5
}
fn default_heading_gain() -> f64 {
    1.5
}
fn default_max_yaw_rate() -> f64 {
    0.5
}
fn default_stop_decel() -> f64 {
    0.15
}
fn default_arrive_distance() -> f64 {
    0.05
}

fn param(field: &'static str, reason: String) -> ControllerError {
    ControllerError::Param { field, reason }
}

impl CourseParams {
    pub fn validate(&self) -> Result<(), ControllerError> {
        if self.waypoints.len() < 2 {
            return Err(param(
                "course.waypoints",
                format!(
                    "{} point(s): a course needs at least 2",
                    self.waypoints.len()
                ),
            ));
        }
        if let Some(i) = self
            .waypoints
            .iter()
            .position(|p| !p.iter().all(|v| v.is_finite()))
        {
            return Err(param(
                "course.waypoints",
                format!("point {i} is not finite"),
            ));
        }
        if let Some(i) = self
            .waypoints
            .windows(2)
            .position(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) < 1e-3)
        {
            return Err(param(
                "course.waypoints",
                format!("points {i} and {} coincide", i + 1),
            ));
        }
        let positive = [
            ("course.speed", self.speed),
            ("course.lookahead", self.lookahead),
            ("course.heading_gain", self.heading_gain),
            ("course.max_yaw_rate", self.max_yaw_rate),
            ("course.stop_decel", self.stop_decel),
            ("course.arrive_distance", self.arrive_distance),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(param(field, format!("{value} must be > 0")));
            }
        }
        if self.speed > 1.5 {
            return Err(param(
                "course.speed",
                format!(
                    "{} m/s: beyond what a trot of these robots walks",
                    self.speed
                ),
            ));
        }
        Ok(())
    }
}

/// What the follower asks of the controller this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourseCommand {
    /// Body velocity (forward, left) in the heading frame, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

/// Follows one course from its start to its end. Allocates only when built.
#[derive(Debug, Clone)]
pub struct CourseFollower {
    params: CourseParams,
    /// Arc length at the start of each waypoint, m.
    arc: Vec<f64>,
    /// Segment the robot was last projected on; only moves forward.
    segment: usize,
    done: bool,
}

/// Angle wrapped to (-pi, pi].
fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

impl CourseFollower {
    pub fn new(params: CourseParams) -> Result<Self, ControllerError> {
        params.validate()?;
        let mut arc = Vec::with_capacity(params.waypoints.len());
        let mut length = 0.0;
        arc.push(0.0);
        for w in params.waypoints.windows(2) {
            length += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            arc.push(length);
        }
        Ok(Self {
            params,
            arc,
            segment: 0,
            done: false,
        })
    }

    /// Path length, m.
    pub fn length(&self) -> f64 {
        self.arc[self.arc.len() - 1]
    }

    /// True once the robot reached the end (it then stands still, trotting in place).
    pub fn done(&self) -> bool {
        self.done
    }

    fn point(&self, i: usize) -> [f64; 2] {
        self.params.waypoints[i]
    }

    /// Unit direction of segment `i` and its length.
    fn direction(&self, i: usize) -> ([f64; 2], f64) {
        let (a, b) = (self.point(i), self.point(i + 1));
        let len = self.arc[i + 1] - self.arc[i];
        ([(b[0] - a[0]) / len, (b[1] - a[1]) / len], len)
    }

    /// Projection of `p` on segment `i`: (distance to it, arc length, unclamped fraction).
    fn project(&self, i: usize, p: [f64; 2]) -> (f64, f64, f64) {
        let a = self.point(i);
        let (d, len) = self.direction(i);
        let along = (p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1];
        let t = along / len;
        let tc = t.clamp(0.0, 1.0);
        let q = [a[0] + d[0] * len * tc, a[1] + d[1] * len * tc];
        let dist = (p[0] - q[0]).hypot(p[1] - q[1]);
        (dist, self.arc[i] + len * tc, t)
    }

    /// Point on the path at arc length `s` (clamped to the path) and the segment it is on.
    fn at_arc(&self, s: f64) -> ([f64; 2], usize) {
        let s = s.clamp(0.0, self.length());
        let last = self.arc.len() - 2;
        let i = (self.segment..=last)
            .find(|&i| s <= self.arc[i + 1])
            .unwrap_or(last);
        let a = self.point(i);
        let (d, _) = self.direction(i);
        let u = s - self.arc[i];
        ([a[0] + d[0] * u, a[1] + d[1] * u], i)
    }

    /// The command for a robot at `position` (world, m) heading `yaw` (rad).
    pub fn command(&mut self, position: &Vector3<f64>, yaw: f64) -> CourseCommand {
        const STILL: CourseCommand = CourseCommand {
            velocity: [0.0, 0.0],
            yaw_rate: 0.0,
        };
        if self.done {
            return STILL;
        }
        let p = [position.x, position.y];
        let last = self.arc.len() - 2;
        // The nearest segment from the current one on, among those that start within reach
        // of where the robot is along the path: progress never goes back, and a later part of
        // a path that crosses itself is not taken for the part being walked (searching every
        // later segment jumped to it on a centimetre of tracking error at the crossing).
        let (_, here, _) = self.project(self.segment, p);
        let reach = here + 2.0 * self.params.lookahead;
        let (mut best, mut best_dist) = (self.segment, f64::INFINITY);
        for i in (self.segment..=last).take_while(|&i| i == self.segment || self.arc[i] <= reach) {
            let (dist, _, _) = self.project(i, p);
            if dist < best_dist - 1e-9 {
                best = i;
                best_dist = dist;
            }
        }
        self.segment = best;
        let (_, s, t) = self.project(best, p);
        // Past the end of the last segment the remaining distance turns negative.
        let remaining = if best == last && t > 1.0 {
            let (_, len) = self.direction(last);
            -(t - 1.0) * len
        } else {
            self.length() - s
        };
        if remaining <= self.params.arrive_distance {
            self.done = true;
            return STILL;
        }
        let p_ = &self.params;
        let speed = p_.speed.min((2.0 * p_.stop_decel * remaining).sqrt());
        let (target, target_segment) = self.at_arc(s + self.params.lookahead);
        let (dx, dy) = (target[0] - p[0], target[1] - p[1]);
        let dist = dx.hypot(dy);
        if dist < 1e-9 {
            return STILL;
        }
        let (vx, vy) = (speed * dx / dist, speed * dy / dist);
        let (sin, cos) = yaw.sin_cos();
        let forward = cos * vx + sin * vy;
        // Side-stepping is slower and less stable than walking forward: at most half the speed.
        let left = (-sin * vx + cos * vy).clamp(-0.5 * p_.speed, 0.5 * p_.speed);
        let (d, _) = self.direction(target_segment);
        let heading_error = wrap(d[1].atan2(d[0]) - yaw);
        let yaw_rate = (p_.heading_gain * heading_error).clamp(-p_.max_yaw_rate, p_.max_yaw_rate);
        CourseCommand {
            velocity: [forward, left],
            yaw_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn course(waypoints: &[[f64; 2]]) -> CourseFollower {
        CourseFollower::new(CourseParams {
            waypoints: waypoints.to_vec(),
            ..toml::from_str("").expect("defaults")
        })
        .expect("valid course")
    }

    /// A kinematic robot that does exactly what it is told, for `seconds` at 100 Hz.
    fn walk(follower: &mut CourseFollower, mut p: [f64; 3], seconds: f64) -> Vec<[f64; 3]> {
        let dt = 0.01;
        let mut path = Vec::new();
        for _ in 0..(seconds / dt) as usize {
            let c = follower.command(&Vector3::new(p[0], p[1], 0.0), p[2]);
            let (sin, cos) = p[2].sin_cos();
            p[0] += (cos * c.velocity[0] - sin * c.velocity[1]) * dt;
            p[1] += (sin * c.velocity[0] + cos * c.velocity[1]) * dt;
            p[2] += c.yaw_rate * dt;
            path.push(p);
        }
        path
    }

    #[test]
    fn walks_a_straight_course_at_speed_and_stops_at_its_end() {
        let mut f = course(&[[0.0, 0.0], [5.0, 0.0]]);
        let path = walk(&mut f, [0.0, 0.0, 0.0], 20.0);
        // Cruising: 0.4 m/s after 2 s.
        let cruise = (path[300][0] - path[200][0]) / 1.0;
        assert!((cruise - 0.4).abs() < 1e-6, "{cruise}");
        assert!(f.done());
        let end = path[path.len() - 1];
        assert!(
            (end[0] - 5.0).abs() < 0.06 && end[1].abs() < 1e-9,
            "{end:?}"
        );
        // Stopped: no motion once done.
        assert_eq!(path[path.len() - 2], end);
    }

    #[test]
    fn closes_a_cross_track_error_and_turns_to_the_path() {
        let mut f = course(&[[0.0, 0.0], [6.0, 0.0]]);
        // Half a metre to the left, heading 0.4 rad off the path.
        let path = walk(&mut f, [0.0, 0.5, 0.4], 6.0);
        let p = path[path.len() - 1];
        assert!(p[1].abs() < 0.02, "cross-track {p:?}");
        assert!(p[2].abs() < 0.02, "heading {p:?}");
        // It never overshoots the path by more than a few centimetres.
        let worst = path.iter().map(|p| -p[1]).fold(0.0, f64::max);
        assert!(worst < 0.05, "overshoot {worst}");
    }

    #[test]
    fn turns_a_corner_and_ends_at_the_last_waypoint() {
        let mut f = course(&[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]]);
        let path = walk(&mut f, [0.0, 0.0, 0.0], 30.0);
        assert!(f.done());
        let end = path[path.len() - 1];
        assert!(
            (end[0] - 3.0).abs() < 0.1 && (end[1] - 2.0).abs() < 0.1,
            "{end:?}"
        );
        // Faces along the last segment (+y).
        assert!(
            (end[2] - std::f64::consts::FRAC_PI_2).abs() < 0.1,
            "{end:?}"
        );
        // Never far from the path: cuts the corner by at most the look-ahead.
        let worst = path
            .iter()
            .map(|p| p[1].abs().min((p[0] - 3.0).abs()))
            .fold(0.0, f64::max);
        assert!(worst < 0.5, "{worst}");
    }

    #[test]
    fn a_course_that_crosses_itself_is_walked_in_order() {
        // Out along x, up, back, then down across the first leg at x = 2.
        let waypoints = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [2.0, 2.0], [2.0, -2.0]];
        let mut f = course(&waypoints);
        // A centimetre off the first leg, through the crossing: still walking along it.
        let mut x = 0.0;
        while x < 3.0 {
            let c = f.command(&Vector3::new(x, 0.01, 0.0), 0.0);
            assert!(
                c.velocity[0] > 0.3 && c.yaw_rate.abs() < 0.1,
                "at x {x}: {c:?}"
            );
            x += 0.004;
        }
        // And the kinematic robot walks the whole loop to the last waypoint.
        let mut f = course(&waypoints);
        let path = walk(&mut f, [0.0, 0.0, 0.0], 60.0);
        assert!(f.done());
        let end = path[path.len() - 1];
        assert!(
            (end[0] - 2.0).abs() < 0.1 && (end[1] + 2.0).abs() < 0.1,
            "{end:?}"
        );
        assert!(
            path.iter().any(|p| p[0] > 3.8 && p[1] > 1.8),
            "skipped the loop"
        );
    }

    #[test]
    fn a_robot_pushed_past_the_end_is_done() {
        let mut f = course(&[[0.0, 0.0], [2.0, 0.0]]);
        let c = f.command(&Vector3::new(2.5, 0.1, 0.0), 0.0);
        assert_eq!(c.velocity, [0.0, 0.0]);
        assert!(f.done());
    }

    #[test]
    fn bad_courses_name_the_field() {
        let err = |waypoints: &[[f64; 2]], speed: f64| {
            CourseFollower::new(CourseParams {
                waypoints: waypoints.to_vec(),
                speed,
                ..toml::from_str("").expect("defaults")
            })
            .expect_err("invalid")
            .to_string()
        };
        assert!(err(&[[0.0, 0.0]], 0.4).contains("course.waypoints"));
        assert!(err(&[[0.0, 0.0], [0.0, 0.0]], 0.4).contains("coincide"));
        assert!(err(&[[0.0, 0.0], [f64::NAN, 0.0]], 0.4).contains("not finite"));
        assert!(err(&[[0.0, 0.0], [1.0, 0.0]], -1.0).contains("course.speed"));
    }
}
