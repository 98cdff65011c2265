//! sawbc's wrench observer T_com,e while walking without a push: a foot the gait already loads
//! but that has not touched down yet pushes on nothing. If the observer counted the force
//! commanded to it as applied, the load the trunk never got would read as an external wrench,
//! one dip per late landing, and the stiffness would adapt to the robot's own steps.

mod common;

use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use sim_plant::Scenario;

#[test]
fn a_late_landing_is_no_external_wrench() {
    let params = SawbcParams {
        velocity: [0.32, 0.0],
        ..SawbcParams::default()
    };
    // sp: the observer runs as in sawbc, and the walk does not depend on what it reads.
    let mut sp = Sawbc::new(common::paper_b(), params, StiffnessMode::FixedSoft)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut plant = common::plant_of(common::paper_b(), Scenario::PaperBRugged, &[]);
    let mut last = None;
    // |T_e,z| summed over the controller ticks after a late landing and over the others.
    let (mut late, mut other) = ((0.0, 0u32), (0.0, 0u32));
    let mut loaded_in_air = false;
    for tick in 0..10_000u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            let out = sp.tick(plant.time(), &input, None, 1);
            // T_e now is the observer's reading of the forces commanded last tick.
            if plant.time() > 3.0 {
                let te_z = sp.external_wrench()[2].abs();
                let bin = if loaded_in_air { &mut late } else { &mut other };
                *bin = (bin.0 + te_z, bin.1 + 1);
            }
            loaded_in_air =
                (0..4).any(|i| !input.contact[i] && out.diagnostics.foot_force[3 * i + 2] > 20.0);
            last = Some(out);
        }
        let a = last
            .as_ref()
            .map(|o| sim_plant::wire::actuation(&o.command));
        plant.advance(a.as_ref());
    }
    let late_ticks = late.1;
    let (late, other) = (late.0 / f64::from(late.1), other.0 / f64::from(other.1));
    eprintln!(
        "mean |T_e,z| after a late landing {late:.1} N ({late_ticks} ticks), otherwise {other:.1} N"
    );
    assert!(
        late_ticks > 50,
        "late landings happen on this course: {late_ticks}"
    );
    // Counting the late foot's commanded load made it about 20 N, against 3 N otherwise.
    assert!(late < 2.0 * other + 2.0, "{late:.1} N against {other:.1} N");
}
