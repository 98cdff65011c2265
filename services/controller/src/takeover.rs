//! Taking over a walking robot from another controller's diagnostics (a live swap, or a
//! restart's last diagnostics): what the new controller's first tick needs, the same for every
//! variant that can.

use nalgebra::{Matrix3, Rotation3, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::{ControllerDiagnostics, LEGS};

use crate::gait::Gait;
use crate::input::ControlInput;

/// What a walking controller's first tick starts from: the feet, and the predecessor's state
/// when it takes over.
#[derive(Debug, Clone, Copy)]
pub struct Start {
    /// Heading at the first tick, rad.
    pub yaw: f64,
    pub handover: Option<Handover>,
    /// Nominal feet, base frame: the measured ones on a fresh start (the robot stands), the
    /// standing pose's when taking over mid-stride (the legs are displaced by the walk).
    pub nominal_foot: [Vector3<f64>; LEGS],
    /// The measured feet, world frame.
    pub feet: [Vector3<f64>; LEGS],
    /// Mean height of the feet on the ground, and the ground plane's points ([`ground_points`]).
    pub ground: f64,
    pub plane_points: [Vector3<f64>; LEGS],
}

impl Start {
    /// At `input` (`r_wb` its base-to-world rotation), taking over from `take_over` if given.
    pub fn new(
        model: &RobotModel,
        input: &ControlInput,
        r_wb: &Matrix3<f64>,
        take_over: Option<ControllerDiagnostics>,
        stand_pose: &[f64; 3],
        mass: f64,
    ) -> Self {
        let (_, _, yaw) = input.orientation.euler_angles();
        // A predecessor that stands (no step period) hands over no gait: this one stands up
        // itself. Taking its phase had the successor trot off from a stand.
        let handover = take_over
            .filter(|d| d.step_period.is_finite() && d.step_period > 0.05)
            .map(|d| Handover::new(&d, model, stand_pose, mass, yaw));
        let feet_b = Leg::ALL.map(|leg| model.foot_position_base(&input.q, leg));
        let (nominal_foot, on_ground) = match &handover {
            Some(h) => (h.nominal_foot, h.on_ground),
            None => (feet_b, [true; LEGS]),
        };
        let feet = feet_b.map(|f| input.position + r_wb * f);
        let (ground, plane_points) = ground_points(&feet, &on_ground);
        Self {
            yaw,
            handover,
            nominal_foot,
            feet,
            ground,
            plane_points,
        }
    }
}

/// The state a controller starts from when it takes over mid-stride.
#[derive(Debug, Clone, Copy)]
pub struct Handover {
    /// Nominal feet (base frame) from the standing pose: mid-stride the measured legs are
    /// displaced by the walk.
    pub nominal_foot: [Vector3<f64>; LEGS],
    /// The standing pose's base height above its feet, m, and its COM (base frame): the
    /// heights to hold. Mid-stride (or after a restart's gap, in which the trunk sags) the
    /// measured height is off by millimetres, and ten swaps in a row would add them up.
    pub stand_height: f64,
    pub stand_com: Vector3<f64>,
    /// The feet on the ground (the predecessor's stance, or all four if it had none).
    pub on_ground: [bool; LEGS],
    /// Leg 0's gait phase and the step period, if it is one a gait can have.
    pub leg0_phase: f64,
    pub period: Option<f64>,
    /// The predecessor's stance forces, world frame, N: the new QP's previous solution.
    pub forces: [Vector3<f64>; LEGS],
    /// The velocity it commanded, heading frame (forward, left), m/s.
    pub velocity: Option<[f64; 2]>,
}

impl Handover {
    /// From the predecessor's diagnostics `d`, for a robot of `mass` kg standing in
    /// `stand_pose` (hip, thigh, calf) and heading `yaw`.
    pub fn new(
        d: &ControllerDiagnostics,
        model: &RobotModel,
        stand_pose: &[f64; 3],
        mass: f64,
        yaw: f64,
    ) -> Self {
        let stand = nalgebra::SVector::<f64, 12>::from_fn(|j, _| stand_pose[j % 3]);
        let on_ground = if d.stance.iter().any(|&s| s != 0) {
            d.stance.map(|s| s != 0)
        } else {
            [true; LEGS]
        };
        let forces = std::array::from_fn(|i| {
            Vector3::new(
                d.foot_force[3 * i],
                d.foot_force[3 * i + 1],
                d.foot_force[3 * i + 2],
            )
        });
        let v_world = Vector3::new(d.desired_momentum[0], d.desired_momentum[1], 0.0) / mass;
        let v = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw) * v_world;
        let nominal_foot = Leg::ALL.map(|leg| model.foot_position_base(&stand, leg));
        Self {
            nominal_foot,
            stand_height: -nominal_foot.iter().map(|f| f.z).sum::<f64>() / LEGS as f64,
            stand_com: model.center_of_mass_base(&stand),
            on_ground,
            leg0_phase: d.gait_phase[0],
            period: (d.step_period.is_finite() && d.step_period > 0.05).then_some(d.step_period),
            forces,
            velocity: v.iter().all(|x| x.is_finite()).then_some([v.x, v.y]),
        }
    }
}

impl Handover {
    /// Walks on where the predecessor was: `gait` at its phase, walking, and at its period
    /// (with `duty`), and the velocity ramp `v_cmd` from the velocity it commanded.
    pub fn resume(&self, gait: &mut Gait, duty: f64, v_cmd: &mut [f64; 2]) {
        gait.resume_at(self.leg0_phase);
        if let Some(period) = self.period {
            let _ = gait.set_timing(period, duty);
        }
        if let Some(v) = self.velocity {
            *v_cmd = v;
        }
    }
}

/// [`crate::WholeBody::take_over`] for a variant that keeps the predecessor in `pending` until
/// its first tick (`started` false) builds its [`Start`] from it. Once started it is in
/// shadow, before the switch-over: the old controller's gait is the one the robot walks, so
/// `gait` follows its phase and period (`duty` is the new controller's). A sample without a
/// gait (a standing or damping predecessor) is not followed.
pub fn accept(
    pending: &mut Option<ControllerDiagnostics>,
    started: bool,
    gait: &mut Gait,
    from: &ControllerDiagnostics,
    duty: f64,
) -> bool {
    if !started {
        *pending = Some(*from);
    } else if from.step_period.is_finite() && from.step_period > 0.05 {
        gait.resume_at(from.gait_phase[0]);
        let _ = gait.set_timing(from.step_period, duty);
    }
    true
}

/// The ground under the robot from its feet (world frame) when only `on_ground` of them are
/// down: their mean height, and the four points for the ground plane with the lifted feet put
/// at that height.
pub fn ground_points(
    feet: &[Vector3<f64>; LEGS],
    on_ground: &[bool; LEGS],
) -> (f64, [Vector3<f64>; LEGS]) {
    let (sum, n) = feet
        .iter()
        .zip(on_ground)
        .filter(|(_, down)| **down)
        .fold((0.0, 0.0), |(s, n), (f, _)| (s + f.z, n + 1.0));
    let ground = sum / n;
    let mut points = *feet;
    for (p, down) in points.iter_mut().zip(on_ground) {
        if !down {
            p.z = ground;
        }
    }
    (ground, points)
}
