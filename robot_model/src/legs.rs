//! Recognising the legs (by hip geometry) and the feet (fixed children of the calves).

use nalgebra::Vector3;
use urdf_rs::Geometry;

use crate::error::ModelError;
use crate::model::{DEFAULT_FOOT_RADIUS, Leg};
use crate::urdf::{Placement, TempBody};

/// Hip joints closer than this to the base's x or y axis cannot be classified (m).
const CLASSIFY_EPS: f64 = 1e-6;

pub(crate) struct Foot {
    pub name: String,
    /// Foot point in the calf body frame.
    pub offset: Vector3<f64>,
    pub radius: f64,
}

/// The foot of the calf body `calf`: a link merged into it (attached by fixed joints),
/// preferring the first one named `*foot*`, else the only one. Its origin is the foot point and
/// its first collision sphere gives the radius.
pub(crate) fn find_foot(
    calf: usize,
    bodies: &[TempBody],
    links: &[urdf_rs::Link],
    order: &[usize],
    placement: &[Option<Placement>],
) -> Result<Foot, ModelError> {
    let calf_link = bodies[calf].link;
    let candidates: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&l| l != calf_link && placement[l].is_some_and(|p| p.body == calf))
        .collect();
    let named = candidates
        .iter()
        .copied()
        .find(|&l| links[l].name.to_lowercase().contains("foot"));
    let foot = match (named, candidates.as_slice()) {
        (Some(f), _) => f,
        (None, [f]) => *f,
        (None, []) => {
            return Err(ModelError::MissingFoot {
                link: links[calf_link].name.clone(),
                reason: "the calf has no link attached by a fixed joint".into(),
            });
        }
        (None, many) => {
            return Err(ModelError::MissingFoot {
                link: links[calf_link].name.clone(),
                reason: format!(
                    "several fixed child links and none named *foot*: {:?}",
                    many.iter()
                        .map(|&l| links[l].name.as_str())
                        .collect::<Vec<_>>()
                ),
            });
        }
    };
    let radius = links[foot]
        .collision
        .iter()
        .find_map(|c| match c.geometry {
            Geometry::Sphere { radius } if radius.is_finite() && radius > 0.0 => Some(radius),
            _ => None,
        })
        .unwrap_or(DEFAULT_FOOT_RADIUS);
    Ok(Foot {
        name: links[foot].name.clone(),
        offset: placement[foot].map_or(Vector3::zeros(), |p| p.pos),
        radius,
    })
}

/// Finds the 4 hip→thigh→calf chains and orders them FR, FL, RR, RL by the hip joint origin in
/// the base frame (front: x > 0, left: y > 0).
pub(crate) fn classify_legs(
    bodies: &[TempBody],
    joints: &[urdf_rs::Joint],
) -> Result<[[usize; 3]; 4], ModelError> {
    let name = |b: usize| bodies[b].joint.map_or("", |j| joints[j].name.as_str());
    let hips = &bodies[0].children;
    if hips.len() != 4 {
        return Err(ModelError::LegClassification {
            joint: hips.iter().map(|&b| name(b)).collect::<Vec<_>>().join(", "),
            reason: format!(
                "the base has {} movable child joints, expected 4 hips",
                hips.len()
            ),
        });
    }
    let mut legs: [Option<[usize; 3]>; 4] = [None; 4];
    for &hip in hips {
        let only_child = |b: usize, what: &str| match bodies[b].children.as_slice() {
            [c] => Ok(*c),
            other => Err(ModelError::LegClassification {
                joint: name(hip).to_string(),
                reason: format!(
                    "the {what} joint `{}` has {} movable children, expected 1",
                    name(b),
                    other.len()
                ),
            }),
        };
        let thigh = only_child(hip, "hip")?;
        let calf = only_child(thigh, "thigh")?;
        if !bodies[calf].children.is_empty() {
            return Err(ModelError::LegClassification {
                joint: name(hip).to_string(),
                reason: format!(
                    "the leg has more than 3 movable joints (below `{}`)",
                    name(calf)
                ),
            });
        }
        let p = bodies[hip].geometry.parent_pos;
        if p.x.abs() < CLASSIFY_EPS || p.y.abs() < CLASSIFY_EPS {
            return Err(ModelError::LegClassification {
                joint: name(hip).to_string(),
                reason: format!(
                    "hip origin ({:.4}, {:.4}) in the base frame is on the base's x or y axis",
                    p.x, p.y
                ),
            });
        }
        let leg = match (p.x > 0.0, p.y > 0.0) {
            (true, false) => Leg::FR,
            (true, true) => Leg::FL,
            (false, false) => Leg::RR,
            (false, true) => Leg::RL,
        };
        if let Some(other) = legs[leg.index()] {
            return Err(ModelError::LegClassification {
                joint: name(hip).to_string(),
                reason: format!(
                    "both `{}` and `{}` sit in the {:?} quadrant",
                    name(other[0]),
                    name(hip),
                    leg
                ),
            });
        }
        legs[leg.index()] = Some([hip, thigh, calf]);
    }
    // Four distinct quadrants were filled, so every entry is Some.
    let mut out = [[0usize; 3]; 4];
    for (o, l) in out.iter_mut().zip(legs) {
        *o = l.ok_or_else(|| ModelError::Tree {
            reason: "leg classification left a quadrant empty".into(),
        })?;
    }
    Ok(out)
}
