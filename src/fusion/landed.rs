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
        return Some((
            grounded(s),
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

/// Whether a land-detector state is on the ground (landed, maybe landed, ground contact).
fn grounded(s: VehicleState) -> bool {
    s != VehicleState::InAir
}

/// The autopilot's lift-off in `(t0, t1]`: its land detector's first change to "in the air"
/// there (PX4 `vehicle_land_detected` with none of landed, maybe landed, ground contact;
/// ArduPilot `EV` 28 NOT_LANDED). Both autopilots set it without delay when the thrust rises
/// (PX4's hysteresis delays only the landed side; ArduCopter clears `land_complete` as the
/// throttle goes up), so what follows it is flight.
pub(super) fn lift_off(log: &FlightLog, t0: f64, t1: f64) -> Option<&StateChange> {
    log.states
        .iter()
        .filter(|c| !c.state.is_arming())
        .find(|c| c.t > t0 && c.t <= t1 && c.state == VehicleState::InAir)
}

/// Every lift-off (`true`) and touch-down (`false`) the autopilot's land detector logged, in
/// time order: each change between "in the air" and any of the ground states (a touch-down
/// at its first ground state, PX4's ground contact before maybe landed and landed). The state
/// before the first change is [`before_change`]'s for a change-only source, else the first
/// sample's. Empty when the log has no land detector.
pub(super) fn ground_transitions(log: &FlightLog) -> Vec<(f64, bool)> {
    let mut changes = log.states.iter().filter(|c| !c.state.is_arming());
    let Some(first) = changes.next() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut on_ground = grounded(first.state);
    if change_only(first) {
        if let Some(before) = before_change(first) {
            if grounded(before) != on_ground {
                out.push((first.t, !on_ground));
            }
        }
    }
    for c in changes {
        let g = grounded(c.state);
        if g != on_ground {
            out.push((c.t, !g));
            on_ground = g;
        }
    }
    out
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

    /// Lift-offs and touch-downs from the land detector: PX4's landed → in the air → ground
    /// contact → maybe landed → landed is one lift-off and one touch-down (at the ground
    /// contact); ArduPilot's first NOT_LANDED is a lift-off from the ground it implies before
    /// it; arming changes are none of them.
    #[test]
    fn lift_offs_and_touch_downs_from_the_land_detector() {
        use VehicleState::*;
        let px4 = log(&[
            (0.3, Landed, "vehicle_land_detected"),
            (1.0, Armed, "vehicle_status"),
            (4.2, InAir, "vehicle_land_detected"),
            (60.0, GroundContact, "vehicle_land_detected"),
            (60.4, MaybeLanded, "vehicle_land_detected"),
            (61.0, Landed, "vehicle_land_detected"),
            (62.0, Disarmed, "vehicle_status"),
        ]);
        assert_eq!(ground_transitions(&px4), vec![(4.2, true), (60.0, false)]);
        assert_eq!(lift_off(&px4, 0.5, 5.5).map(|c| c.t), Some(4.2));
        assert_eq!(lift_off(&px4, 0.5, 4.0), None);
        assert_eq!(lift_off(&px4, 4.2, 9.0), None);
        let ap = log(&[
            (2.0, Armed, "EV"),
            (3.4, InAir, "EV"),
            (90.0, MaybeLanded, "EV"),
            (91.0, Landed, "EV"),
            (95.0, InAir, "EV"),
        ]);
        assert_eq!(
            ground_transitions(&ap),
            vec![(3.4, true), (90.0, false), (95.0, true)]
        );
        assert!(ground_transitions(&log(&[(0.0, Armed, "EV")])).is_empty());
        // A log that starts in the air and lands: one touch-down.
        let late = log(&[(50.0, Landed, "EV")]);
        assert_eq!(ground_transitions(&late), vec![(50.0, false)]);
    }
}
