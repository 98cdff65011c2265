//! The legs of a trot, commanded the same way by every walking variant (vmc, zmp, sawbc): a
//! stance leg turns its support force into joint torques, a swing leg follows the spline from
//! where it lifted off to a Raibert-style foothold on the fitted ground. The variants differ
//! only in the swing foot's Cartesian force law, which they pass in.

use nalgebra::{Rotation3, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::{ControllerDiagnostics, JointCommand, LEGS};

use crate::diagnostics::{self, LegDiagnostics};
use crate::gait::Gait;
use crate::ground::GroundPlane;
use crate::input::ControlInput;
use crate::leg_command::{swing_joint_targets, write_leg};
use crate::swing::{SwingProfile, foothold, lift_off_estimate};

/// The legs' gains that every walking variant's params carry.
#[derive(Debug, Clone, Copy)]
pub struct StepGains {
    /// Raibert foothold gain k (x, y), s.
    pub foothold_gain: [f64; 2],
    /// Apex of the swing spline above the straight line, m.
    pub swing_height: f64,
    /// Joint PD of a swing leg towards the spline point's IK.
    pub swing_joint_kp: f64,
    pub swing_joint_kd: f64,
    /// Joint damping of a stance leg against motion the trunk's reference does not imply.
    pub stance_joint_kd: f64,
}

/// What the legs take from one tick: the measured state, the feet, the trunk's reference and
/// which legs carry the body with what force. World frame unless named.
pub struct StepTick<'a> {
    pub model: &'a RobotModel,
    pub gait: &'a Gait,
    /// The ground the feet land on.
    pub ground: &'a GroundPlane,
    pub input: &'a ControlInput,
    /// Base to world.
    pub r_wb: &'a nalgebra::Matrix3<f64>,
    /// The feet in the base frame and in the world.
    pub foot_b: &'a [Vector3<f64>; LEGS],
    pub foot_w: &'a [Vector3<f64>; LEGS],
    /// Measured angular velocity.
    pub w_world: &'a Vector3<f64>,
    /// Desired base velocity and angular velocity.
    pub v_des: &'a Vector3<f64>,
    pub w_des: &'a Vector3<f64>,
    /// The commanded heading (yaw): the foothold gains are per heading axis.
    pub heading: &'a Rotation3<f64>,
    /// Standing foot positions, base frame: each hip's nominal foot point.
    pub nominal_foot: &'a [Vector3<f64>; LEGS],
    /// Legs that carry the body this tick, and their forces on the robot (0 on a swing leg).
    pub support: &'a [bool; LEGS],
    pub forces: &'a [Vector3<f64>; LEGS],
    /// The stance flag the diagnostics show: the schedule (a variant that lets a foot land
    /// early supports on it before its scheduled stance).
    pub scheduled: &'a [bool; LEGS],
    pub gains: StepGains,
}

/// Where each swing started and where it lands, and the spline between them.
pub struct Stepping {
    profile: SwingProfile,
    swing_start: [Vector3<f64>; LEGS],
    foothold: [Vector3<f64>; LEGS],
    /// Legs not yet seen in stance since the reset: if the first tick finds one swinging (a
    /// take-over or restart mid-walk), its lift-off is not known and its spline is started
    /// through where the foot is.
    unseen_lift_off: [bool; LEGS],
}

impl Default for Stepping {
    fn default() -> Self {
        Self {
            profile: SwingProfile::new(),
            swing_start: [Vector3::zeros(); LEGS],
            foothold: [Vector3::zeros(); LEGS],
            unseen_lift_off: [false; LEGS],
        }
    }
}

impl Stepping {
    /// Every foot planted where it stands.
    pub fn reset(&mut self, feet: &[Vector3<f64>; LEGS]) {
        self.swing_start = *feet;
        self.foothold = *feet;
        self.unseen_lift_off = [true; LEGS];
    }

    /// Writes every leg's joint command and its diagnostics. A swing foot is pulled along its
    /// spline by `swing_force(leg index, position error, velocity error)` (errors target minus
    /// foot, world; the force on the foot, N).
    pub fn command(
        &mut self,
        tick: &StepTick<'_>,
        mut swing_force: impl FnMut(usize, Vector3<f64>, Vector3<f64>) -> Vector3<f64>,
        command: &mut JointCommand,
        diagnostics: &mut ControllerDiagnostics,
    ) {
        let input = tick.input;
        let g = tick.gains;
        let r_wb = tick.r_wb;
        let r_bw = r_wb.transpose();
        for leg in Leg::ALL {
            let i = leg.index();
            // This swing's length, and the stance it lands into (a new duty factor holds
            // from the touch-down).
            let (t_sw, t_st) = (tick.gait.swing_time(i), tick.gait.next_stance_time());
            let j0 = leg.first_joint();
            let jac = tick.model.leg_jacobian(&input.q, leg);
            let q_leg = Vector3::new(input.q[j0], input.q[j0 + 1], input.q[j0 + 2]);
            let qd_leg = Vector3::new(input.qd[j0], input.qd[j0 + 1], input.qd[j0 + 2]);
            let foot_w = tick.foot_w[i];
            let (tau, q_des, qd_des, kp, kd);
            if tick.support[i] {
                // The force acts on the robot; the foot pushes the ground with its opposite.
                tau = jac.transpose() * (r_bw * -tick.forces[i]);
                // A planted foot moves relative to the base opposite to the desired trunk
                // motion: damp only deviations from that, not the walking itself.
                let rel_v = -(r_bw * tick.v_des + (r_bw * tick.w_des).cross(&tick.foot_b[i]));
                let qd_walk = jac.try_inverse().map_or(Vector3::zeros(), |ji| ji * rel_v);
                (q_des, qd_des, kp, kd) = (q_leg, qd_walk, 0.0, g.stance_joint_kd);
                self.swing_start[i] = foot_w;
                self.foothold[i] = foot_w;
                self.unseen_lift_off[i] = false;
            } else {
                let s = tick.gait.swing_progress(i);
                let remaining = (1.0 - s) * t_sw;
                // Hip's nominal foot point at touch-down: base carried on at its velocity and
                // yaw rate for the rest of the swing and half the next stance.
                let yaw_td = Rotation3::from_axis_angle(
                    &Vector3::z_axis(),
                    input.orientation.euler_angles().2 + tick.w_world.z * (remaining + t_st / 2.0),
                );
                let nominal = tick.nominal_foot[i];
                let hip_td = input.position
                    + input.velocity * remaining
                    + yaw_td * Vector3::new(nominal.x, nominal.y, 0.0);
                let mut target = foothold(
                    &hip_td,
                    &input.velocity,
                    tick.v_des,
                    t_st,
                    &g.foothold_gain,
                    tick.heading,
                    0.0,
                );
                // Land on the fitted ground, not at the lift-off height (ramps, steps).
                target.z = tick.ground.height(target.x, target.y);
                self.foothold[i] = target;
                if self.unseen_lift_off[i] {
                    self.unseen_lift_off[i] = false;
                    let since = s * t_sw;
                    let mut lift_off = lift_off_estimate(
                        &input.position,
                        tick.v_des,
                        input.orientation.euler_angles().2 - tick.w_world.z * since,
                        &nominal,
                        since,
                        tick.gait.stance_time(i),
                    );
                    lift_off.z = tick.ground.height(lift_off.x, lift_off.y);
                    let start = self.profile.take_over_start(&foot_w, &target, &lift_off, s);
                    self.swing_start[i] = start;
                }
                let (p_t, v_t) =
                    self.profile
                        .point(&self.swing_start[i], &target, g.swing_height, s, t_sw);
                let v_foot = input.velocity
                    + r_wb * (input.angular_velocity.cross(&tick.foot_b[i]) + jac * qd_leg);
                let f = swing_force(i, p_t - foot_w, v_t - v_foot);
                tau = jac.transpose() * (r_bw * f);
                (q_des, qd_des, kp, kd) = swing_joint_targets(
                    tick.model,
                    leg,
                    input,
                    &r_bw,
                    &jac,
                    &q_leg,
                    (&p_t, &v_t),
                    (g.swing_joint_kp, g.swing_joint_kd),
                );
            }
            write_leg(command, j0, &tau, &q_des, &qd_des, (kp, kd));
            let leg_diagnostics = LegDiagnostics {
                foothold: &self.foothold[i],
                foot: &foot_w,
                force: &tick.forces[i],
                phase: tick.gait.leg_phase(i),
                stance: tick.scheduled[i],
            };
            diagnostics::write_leg(diagnostics, i, &leg_diagnostics);
        }
    }
}
