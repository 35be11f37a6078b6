//! Flight-mode names: ArduPilot's mode numbers per vehicle type, PX4's `nav_state` and its
//! MAVLink `custom_mode` (main and sub mode).
//!
//! From the autopilots' sources: ArduPilot `ArduCopter/mode.h`, `ArduPlane/mode.h`,
//! `Rover/mode.h`, `ArduSub/defines.h`, `AntennaTracker/mode.h` (`enum class Number`); PX4
//! `msg/VehicleStatus.msg` (`NAVIGATION_STATE_*`) and `src/modules/commander/px4_custom_mode.h`.

/// The ArduPilot vehicle types, which number their modes differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Vehicle {
    Copter,
    Plane,
    Rover,
    Sub,
    Tracker,
    Blimp,
}

impl Vehicle {
    /// From the vehicle a log names (`Copter`, `Copter (QUAD)`, `ArduPlane V4.1`).
    pub fn from_name(name: &str) -> Option<Vehicle> {
        let n = name.to_ascii_lowercase();
        let has = |w: &str| n.contains(w);
        Some(if has("copter") || has("heli") {
            Vehicle::Copter
        } else if has("plane") {
            Vehicle::Plane
        } else if has("rover") || has("boat") {
            Vehicle::Rover
        } else if has("sub") {
            Vehicle::Sub
        } else if has("tracker") {
            Vehicle::Tracker
        } else if has("blimp") {
            Vehicle::Blimp
        } else {
            return None;
        })
    }

    /// From a HEARTBEAT's MAV_TYPE, as ArduPilot reports its vehicle; `None` for a type that is
    /// not a vehicle (a ground station, a gimbal, a camera …).
    pub fn from_mav_type(ty: u32) -> Option<Vehicle> {
        Some(match ty {
            2 | 3 | 4 | 13 | 14 | 15 | 29 | 35 => Vehicle::Copter,
            1 | 16 | 19..=25 => Vehicle::Plane,
            10 | 11 => Vehicle::Rover,
            12 => Vehicle::Sub,
            5 => Vehicle::Tracker,
            7 => Vehicle::Blimp,
            _ => return None,
        })
    }
}

/// Whether a HEARTBEAT of this MAV_TYPE comes from a vehicle (not a ground station, gimbal,
/// camera, ADS-B receiver, onboard computer or other peripheral).
pub(crate) fn is_vehicle_type(ty: u32) -> bool {
    matches!(ty, 1..=5 | 7..=17 | 19..=25 | 28 | 29 | 35)
}

/// ArduPilot's name of mode `n` of `vehicle`.
pub(crate) fn ardupilot(vehicle: Vehicle, n: u32) -> Option<&'static str> {
    let copter: &[(u32, &str)] = &[
        (0, "STABILIZE"),
        (1, "ACRO"),
        (2, "ALT_HOLD"),
        (3, "AUTO"),
        (4, "GUIDED"),
        (5, "LOITER"),
        (6, "RTL"),
        (7, "CIRCLE"),
        (9, "LAND"),
        (11, "DRIFT"),
        (13, "SPORT"),
        (14, "FLIP"),
        (15, "AUTOTUNE"),
        (16, "POSHOLD"),
        (17, "BRAKE"),
        (18, "THROW"),
        (19, "AVOID_ADSB"),
        (20, "GUIDED_NOGPS"),
        (21, "SMART_RTL"),
        (22, "FLOWHOLD"),
        (23, "FOLLOW"),
        (24, "ZIGZAG"),
        (25, "SYSTEMID"),
        (26, "AUTOROTATE"),
        (27, "AUTO_RTL"),
        (28, "TURTLE"),
    ];
    let plane: &[(u32, &str)] = &[
        (0, "MANUAL"),
        (1, "CIRCLE"),
        (2, "STABILIZE"),
        (3, "TRAINING"),
        (4, "ACRO"),
        (5, "FBWA"),
        (6, "FBWB"),
        (7, "CRUISE"),
        (8, "AUTOTUNE"),
        (10, "AUTO"),
        (11, "RTL"),
        (12, "LOITER"),
        (13, "TAKEOFF"),
        (14, "AVOID_ADSB"),
        (15, "GUIDED"),
        (16, "INITIALISING"),
        (17, "QSTABILIZE"),
        (18, "QHOVER"),
        (19, "QLOITER"),
        (20, "QLAND"),
        (21, "QRTL"),
        (22, "QAUTOTUNE"),
        (23, "QACRO"),
        (24, "THERMAL"),
        (25, "LOITER_ALT_QLAND"),
    ];
    let rover: &[(u32, &str)] = &[
        (0, "MANUAL"),
        (1, "ACRO"),
        (3, "STEERING"),
        (4, "HOLD"),
        (5, "LOITER"),
        (6, "FOLLOW"),
        (7, "SIMPLE"),
        (8, "DOCK"),
        (9, "CIRCLE"),
        (10, "AUTO"),
        (11, "RTL"),
        (12, "SMART_RTL"),
        (15, "GUIDED"),
        (16, "INITIALISING"),
    ];
    let sub: &[(u32, &str)] = &[
        (0, "STABILIZE"),
        (1, "ACRO"),
        (2, "ALT_HOLD"),
        (3, "AUTO"),
        (4, "GUIDED"),
        (7, "CIRCLE"),
        (9, "SURFACE"),
        (16, "POSHOLD"),
        (19, "MANUAL"),
        (20, "MOTOR_DETECT"),
        (21, "SURFTRAK"),
    ];
    let tracker: &[(u32, &str)] = &[
        (0, "MANUAL"),
        (1, "STOP"),
        (2, "SCAN"),
        (3, "SERVO_TEST"),
        (4, "GUIDED"),
        (10, "AUTO"),
        (16, "INITIALISING"),
    ];
    let blimp: &[(u32, &str)] = &[(0, "LAND"), (1, "MANUAL"), (2, "VELOCITY"), (3, "LOITER")];
    let table = match vehicle {
        Vehicle::Copter => copter,
        Vehicle::Plane => plane,
        Vehicle::Rover => rover,
        Vehicle::Sub => sub,
        Vehicle::Tracker => tracker,
        Vehicle::Blimp => blimp,
    };
    table.iter().find(|(k, _)| *k == n).map(|(_, name)| *name)
}

/// PX4's name of `vehicle_status.nav_state` `n` (`NAVIGATION_STATE_*`).
pub(crate) fn px4_nav_state(n: u32) -> Option<&'static str> {
    const NAMES: [&str; 24] = [
        "MANUAL",
        "ALTCTL",
        "POSCTL",
        "AUTO_MISSION",
        "AUTO_LOITER",
        "AUTO_RTL",
        "AUTO_RCRECOVER",
        "AUTO_RTGS",
        "AUTO_LANDENGFAIL",
        "AUTO_LANDGPSFAIL",
        "ACRO",
        "UNUSED",
        "DESCEND",
        "TERMINATION",
        "OFFBOARD",
        "STAB",
        "RATTITUDE",
        "AUTO_TAKEOFF",
        "AUTO_LAND",
        "AUTO_FOLLOW_TARGET",
        "AUTO_PRECLAND",
        "ORBIT",
        "AUTO_VTOL_TAKEOFF",
        "EXTERNAL1",
    ];
    NAMES.get(usize::try_from(n).ok()?).copied()
}

/// PX4's name of a HEARTBEAT `custom_mode`: main mode in bits 16–23, sub mode (of AUTO) in
/// bits 24–31.
pub(crate) fn px4_custom_mode(custom: u32) -> Option<String> {
    let main = (custom >> 16) & 0xff;
    let sub = custom >> 24;
    let main_name = match main {
        1 => "MANUAL",
        2 => "ALTCTL",
        3 => "POSCTL",
        4 => "AUTO",
        5 => "ACRO",
        6 => "OFFBOARD",
        7 => "STABILIZED",
        8 => "RATTITUDE",
        9 => "SIMPLE",
        10 => "TERMINATION",
        _ => return None,
    };
    if main != 4 {
        return Some(main_name.to_owned());
    }
    let sub_name = match sub {
        1 => "READY",
        2 => "TAKEOFF",
        3 => "LOITER",
        4 => "MISSION",
        5 => "RTL",
        6 => "LAND",
        7 => "RTGS",
        8 => "FOLLOW_TARGET",
        9 => "PRECLAND",
        10 => "VTOL_TAKEOFF",
        _ => return Some("AUTO".to_owned()),
    };
    Some(format!("AUTO_{sub_name}"))
}

/// The name used for a mode number no table names.
pub(crate) fn unnamed(n: u32) -> String {
    format!("mode {n}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_autopilots_enums() {
        // ArduCopter: 2 ALT_HOLD, 5 LOITER, 9 LAND; ArduPlane: 5 FBWA, 10 AUTO.
        assert_eq!(ardupilot(Vehicle::Copter, 2), Some("ALT_HOLD"));
        assert_eq!(ardupilot(Vehicle::Copter, 9), Some("LAND"));
        assert_eq!(ardupilot(Vehicle::Plane, 5), Some("FBWA"));
        assert_eq!(ardupilot(Vehicle::Plane, 10), Some("AUTO"));
        assert_eq!(ardupilot(Vehicle::Copter, 8), None);
        // PX4 NAVIGATION_STATE_AUTO_MISSION = 3, AUTO_RTL = 5, STAB = 15, AUTO_LAND = 18.
        assert_eq!(px4_nav_state(3), Some("AUTO_MISSION"));
        assert_eq!(px4_nav_state(5), Some("AUTO_RTL"));
        assert_eq!(px4_nav_state(15), Some("STAB"));
        assert_eq!(px4_nav_state(18), Some("AUTO_LAND"));
        // PX4 custom_mode: AUTO (4) << 16 | MISSION (4) << 24; POSCTL (3) << 16.
        assert_eq!(
            px4_custom_mode(4 << 16 | 4 << 24).as_deref(),
            Some("AUTO_MISSION")
        );
        assert_eq!(px4_custom_mode(3 << 16).as_deref(), Some("POSCTL"));
        assert_eq!(Vehicle::from_name("Copter (QUAD)"), Some(Vehicle::Copter));
        assert_eq!(Vehicle::from_mav_type(2), Some(Vehicle::Copter));
        assert_eq!(Vehicle::from_mav_type(6), None);
        assert!(!is_vehicle_type(6));
    }
}
