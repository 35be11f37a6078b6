//! The autopilot's own word on whether the vehicle stands on the ground at the start of a log:
//! its land detector and its arming state ([`crate::logs::StateChange`]), the strongest
//! evidence [`super::ground::detect`] has.
//!
//! | source | kind | logged |
//! |---|---|---|
//! | PX4 `vehicle_land_detected` | landed, maybe landed, ground contact, or none of them (in the air) | every change and about once a second: its first sample is the state then |
//! | PX4 `vehicle_status.arming_state`, MAVLink `HEARTBEAT.base_mode` | armed, disarmed | about once a second: the first sample is the state then |
//! | ArduPilot `EV` (10/11 armed/disarmed, 17/18 maybe landed/landed, 28 not landed), `ARM` | both | only at a change: the first one also says what the state was before it (a NOT_LANDED follows a landed vehicle) |
//!
//! The state in force at the window's start is the last one at or before it, else (a change
//! logged later) the one the first change left, else the first sample inside the window.
//! Landed, maybe landed or ground contact says "on the ground", not landed says "in the air";
//! disarmed says "on the ground" (neither autopilot disarms in flight unless forced); armed
//! alone says nothing (a vehicle is armed on the ground before it takes off).
//!
//! ## Why it outranks the other evidence
//!
//! PX4's land detector (`LNDMC_*`) and ArduCopter's (`land_complete`, `LAND_DETECTOR_*`)
//! decide from what a log does not give altfuse: the thrust or throttle demanded, the motors'
//! state, and their own estimator's vertical speed, held over a trigger time (PX4
//! `LNDMC_TRIG_TIME`, ArduCopter 1 s). altfuse's other evidence (the height above the
//! autopilot's origin, the baro's vertical speed, the mean acceleration) cannot tell a steady
//! hover at the origin's height from standing on the ground, and a vehicle that landed away
//! from its origin reads metres above it. So where the autopilot's state is logged it decides,
//! and the report names the evidence that disagreed.

use crate::logs::{FlightLog, StateChange, VehicleState};

/// Whether the state's source logs only changes (ArduPilot `EV`, `ARM`).
fn change_only(c: &StateChange) -> bool {
    c.source == "EV" || c.source == "ARM"
}

/// The state a change-only source was in before its first change `c`, when that says one.
fn before_change(c: &StateChange) -> Option<VehicleState> {
    Some(match c.state {
        VehicleState::InAir => VehicleState::Landed,
        VehicleState::Landed | VehicleState::MaybeLanded | VehicleState::GroundContact => {
            VehicleState::InAir
        }
        VehicleState::Armed => VehicleState::Disarmed,
        VehicleState::Disarmed => VehicleState::Armed,
    })
}

/// The state of one kind (arming or land detector) in force at `t0`, and how it is known.
fn state_at(log: &FlightLog, arming: bool, t0: f64, t1: f64) -> Option<(VehicleState, String)> {
    let of_kind = || log.states.iter().filter(|c| c.state.is_arming() == arming);
    if let Some(c) = of_kind().rfind(|c| c.t <= t0) {
        return Some((c.state, format!("{} at {:.1} s", c.source, c.t)));
    }
    let first = of_kind().next()?;
    if change_only(first) {
        let s = before_change(first)?;
        return Some((
            s,
            format!(
                "until {} at {:.1} s, the first {} change",
                first.state, first.t, first.source
            ),
        ));
    }
    (first.t <= t1).then(|| (first.state, format!("{} at {:.1} s", first.source, first.t)))
}

/// The autopilot's verdict on `[t0, t1]`: on the ground (`true`) or in the air, and the
/// evidence in words; `None` when the log has no state that decides.
pub(super) fn autopilot_says(log: &FlightLog, t0: f64, t1: f64) -> Option<(bool, String)> {
    if let Some((s, how)) = state_at(log, false, t0, t1) {
        let on_ground = s != VehicleState::InAir;
        return Some((
            on_ground,
            format!("the autopilot's land detector says {s} ({how})"),
        ));
    }
    match state_at(log, true, t0, t1)? {
        (VehicleState::Disarmed, how) => Some((
            true,
            format!("the autopilot is disarmed ({how}): its motors are stopped"),
        )),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::Clock;

    fn log(states: &[(f64, VehicleState, &str)]) -> FlightLog {
        let mut log = FlightLog::empty(Clock::Boot, 0.0);
        log.states = states
            .iter()
            .map(|&(t, state, source)| StateChange {
                t,
                state,
                source: source.into(),
            })
            .collect();
        log
    }

    /// The state at the window's start: the last sample before it; a change-only source's
    /// first change tells the state before it; a periodic source's first sample counts only
    /// inside the window; armed alone decides nothing, disarmed says the ground.
    #[test]
    fn the_state_in_force_at_the_window_start_decides() {
        use VehicleState::*;
        type States<'a> = &'a [(f64, VehicleState, &'a str)];
        let cases: [(States, Option<bool>); 9] = [
            (&[(0.5, InAir, "vehicle_land_detected")], Some(false)),
            (&[(0.5, Landed, "vehicle_land_detected")], Some(true)),
            (&[(0.5, GroundContact, "vehicle_land_detected")], Some(true)),
            // PX4's first sample after the window says nothing about the window.
            (&[(9.0, InAir, "vehicle_land_detected")], None),
            // ArduPilot: NOT_LANDED at 30 s means landed until then; LAND_COMPLETE at 30 s
            // means in the air until then.
            (&[(0.0, Armed, "EV"), (30.0, InAir, "EV")], Some(true)),
            (&[(0.0, Armed, "EV"), (30.0, Landed, "EV")], Some(false)),
            (&[(0.0, Armed, "EV")], None),
            (&[(0.2, Disarmed, "HEARTBEAT")], Some(true)),
            // The land detector outranks the arming state.
            (
                &[
                    (0.0, Disarmed, "vehicle_status"),
                    (0.1, InAir, "vehicle_land_detected"),
                ],
                Some(false),
            ),
        ];
        for (states, want) in cases {
            let got = autopilot_says(&log(states), 1.0, 6.0);
            assert_eq!(got.as_ref().map(|g| g.0), want, "{states:?}: {got:?}");
        }
        let (_, why) =
            autopilot_says(&log(&[(0.0, Armed, "EV"), (3.5, InAir, "EV")]), 0.0, 5.0).unwrap();
        assert_eq!(
            why,
            "the autopilot's land detector says landed (until in the air at 3.5 s, the first EV change)"
        );
    }
}
