//! The flight-log types every reader produces: sample streams on one clock, in SI units, and
//! the report of what was read.

use super::*;

/// The format a file was recognised as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    /// PX4 ULog topic exported by pyulog's `ulog2csv`.
    Px4Csv,
    /// ArduPilot DataFlash message type exported by `mavlogdump --format csv`.
    ArduPilotCsv,
    /// MAVLink telemetry exported by `mavlogdump --format csv` (`TYPE.field` columns).
    MavlinkCsv,
    /// Any other table with a time column; roles from the header names or the [`ColumnMap`].
    Generic,
    /// A binary log, skipped: it has to be converted to CSV first.
    Binary(BinaryKind),
    /// Not a log (e.g. a `README.md`), skipped.
    NotALog,
    /// A CSV that could not be read; the error is in [`FileReport::notes`].
    Unreadable,
}

/// Which binary log a skipped file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryKind {
    /// PX4 ULog (`.ulg`): convert with `ulog2csv`.
    ULog,
    /// ArduPilot DataFlash (`.bin`): convert with `mavlogdump.py --format csv --types TYPE`.
    DataFlash,
    /// MAVLink telemetry log (`.tlog`): convert with `mavlogdump.py --format csv`.
    Tlog,
    /// Some other binary data.
    Other,
}

/// The clock the times of a [`FlightLog`] are on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Clock {
    /// The autopilot's time since boot (PX4 `timestamp`, ArduPilot `TimeUS`, MAVLink
    /// `time_boot_ms`/`time_usec`).
    Boot,
    /// Unix time in s (the `timestamp` column `mavlogdump` writes: derived from GPS time for a
    /// DataFlash log, the ground station's receive time for a tlog).
    UnixEpoch,
    /// Local date and clock time of a ground-station export (`Date`, `Time`), as seconds since
    /// 1970-01-01 00:00 local time; the time zone is unknown.
    LocalTime,
    /// The time column of one generic table (named), which no other file shares.
    Table(String),
}

impl Clock {
    pub(crate) fn preference(&self) -> u8 {
        match self {
            Clock::Boot => 0,
            Clock::UnixEpoch => 1,
            Clock::LocalTime => 2,
            Clock::Table(_) => 3,
        }
    }
}

impl fmt::Display for Clock {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Clock::Boot => f.write_str("time since autopilot boot"),
            Clock::UnixEpoch => f.write_str("Unix time (mavlogdump `timestamp`)"),
            Clock::LocalTime => f.write_str("local date and time (time zone unknown)"),
            Clock::Table(name) => write!(f, "the time column of {name}"),
        }
    }
}

/// What an altitude's zero is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AltFrame {
    /// Above mean sea level (GPS MSL, an EKF's global altitude).
    Msl,
    /// Pressure altitude of the standard atmosphere (1013.25 hPa at 0 m), e.g. PX4
    /// `baro_alt_meter`: tens of metres away from MSL on most days.
    StandardAtmosphere,
    /// Above a local zero (boot, home, EKF origin): see the stream's `datum`.
    Relative,
    /// A generic table's column whose name does not say.
    Unknown,
    /// Above the ground under the vehicle: an autopilot's own height above ground (PX4
    /// `vehicle_local_position.dist_bottom`), never a reference for the altitude.
    Ground,
}

/// Where a column's unit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitSource {
    /// Defined by the log format (message definition).
    Format,
    /// Read from the column name (`…_pa`, `…_mm`, `TimeUS`).
    ColumnName,
    /// Guessed from the magnitude of the values (see [`units`]).
    Magnitude,
    /// Given by the user's [`ColumnMap`].
    ColumnMap,
    /// Inferred from the sample rate (a generic table's bare time column, see
    /// [`units::guess_time_unit`]).
    SampleRate,
    /// Nothing said: the SI unit was assumed.
    Default,
}

/// One column a reader used.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnUse {
    /// The column's header.
    pub column: String,
    /// What it was used as, e.g. `BARO pressure`, `time`.
    pub used_as: String,
    /// The unit it was read in (converted to SI in the streams).
    pub unit: Unit,
    /// Where that unit came from.
    pub unit_source: UnitSource,
}

/// Rows of one stream of a file that were dropped, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Dropped {
    /// The stream (or `*` for the whole file).
    pub stream: String,
    /// How many rows.
    pub rows: usize,
    /// Why, in words.
    pub reason: String,
    /// The first few line numbers (1-based) concerned.
    pub lines: Vec<u64>,
}

/// What happened to one input file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileReport {
    /// The file name.
    pub name: String,
    /// The format it was recognised as.
    pub format: LogFormat,
    /// PX4 topic (`vehicle_air_data`), ArduPilot message type (`BARO`), MAVLink message types
    /// found (`SCALED_PRESSURE, GPS_RAW_INT`); `None` for generic tables and skipped files.
    pub topic: Option<String>,
    /// Data rows in the file (not counting the header).
    pub rows: usize,
    /// The time column(s), their units and clocks.
    pub time_columns: Vec<String>,
    /// Every column used, with the unit assumed.
    pub columns: Vec<ColumnUse>,
    /// The streams this file contributed to.
    pub streams: Vec<String>,
    /// Rows dropped, per stream and reason.
    pub dropped: Vec<Dropped>,
    /// Everything else worth saying (units detected by magnitude, columns ignored, the text
    /// encoding when it was not plain UTF-8, why the file was skipped).
    pub notes: Vec<String>,
    /// Problems in the file that were worked around (two columns with one name); each is also
    /// in [`FlightLog::warnings`], after the file name.
    pub warnings: Vec<String>,
    /// Every header name of a generic table, as the reader split it (whatever its delimiter),
    /// for a column-mapping panel; empty for the autopilot formats and skipped files.
    pub headers: Vec<String>,
    /// For a binary log: the records read per message type (ULog: `topic_multiid`; DataFlash
    /// and MAVLink: the type name), as pyulog and pymavlink count them; empty otherwise.
    pub messages: BTreeMap<String, usize>,
    /// Whether the row numbers of this file ([`Dropped::lines`], the lines in warnings) are
    /// the byte offsets of a binary log's records rather than CSV line numbers.
    pub rows_are_offsets: bool,
}

impl FileReport {
    pub(crate) fn new(name: &str, format: LogFormat) -> FileReport {
        FileReport {
            name: name.to_owned(),
            format,
            topic: None,
            rows: 0,
            time_columns: Vec::new(),
            columns: Vec::new(),
            streams: Vec::new(),
            dropped: Vec::new(),
            notes: Vec::new(),
            warnings: Vec::new(),
            headers: Vec::new(),
            messages: BTreeMap::new(),
            rows_are_offsets: false,
        }
    }
}

/// One GPS altitude sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// Altitude (m, up), in the stream's frame ([`GpsStream`]'s `meta`; MSL for every autopilot format).
    pub alt: f64,
    /// Receiver-reported 1σ vertical accuracy (m), when logged (PX4 `epv`, ArduPilot `GPA.VAcc`,
    /// MAVLink `v_acc`).
    pub vacc: Option<f64>,
    /// Whether the receiver had at least a 3D fix (fix type ≥ 3); `true` when no fix column exists.
    pub fix_ok: bool,
}

/// One barometer sample; at least one of `pressure_pa` and `alt_m` is present.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaroSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// Static pressure (Pa).
    pub pressure_pa: Option<f64>,
    /// The barometric altitude the autopilot logged (m, up), in the frame of the stream's `meta`.
    pub alt_m: Option<f64>,
    /// Sensor temperature (°C); usually the die temperature, not the outside air.
    pub temp_c: Option<f64>,
}

/// Which accelerometer axes a stream has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelAxes {
    /// All three body axes.
    Xyz,
    /// Only the body z axis was logged; `body[0]` and `body[1]` are 0 and mean nothing.
    ZOnly,
}

/// One accelerometer sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// Specific force (m/s²) in body FRD axes: about [0, 0, −9.8] level at rest.
    pub body: [f64; 3],
}

/// One attitude sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// Roll (rad), right wing down positive.
    pub roll: f64,
    /// Pitch (rad), nose up positive.
    pub pitch: f64,
}

/// One sample of the autopilot's own altitude estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// Altitude (m, up positive) in the stream's frame.
    pub alt: f64,
}

/// One camera trigger (a photo), with what the autopilot logged beside it: ArduPilot `CAM`
/// (the camera's feedback) and `TRIG` (the trigger command), PX4 `camera_capture`, MAVLink
/// `CAMERA_FEEDBACK`. Values are as logged (converted to SI), `None` where the message has no
/// such field or its value is not plausible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// The image index the log gives (ArduPilot `Img`, PX4 `seq`, MAVLink `img_idx`); `None`
    /// where it logs none (ArduPilot 3.6 `CAM`): number the photos in time order then.
    pub image: Option<u32>,
    /// Latitude (degrees, WGS84).
    pub lat: Option<f64>,
    /// Longitude (degrees, WGS84).
    pub lon: Option<f64>,
    /// The autopilot's altitude (m MSL): ArduPilot `Alt`, PX4 `alt`, MAVLink `alt_msl`.
    pub alt_msl: Option<f64>,
    /// The autopilot's height above home (m): ArduPilot `RelAlt`, MAVLink `alt_rel`.
    pub rel_alt: Option<f64>,
    /// The GPS altitude (m MSL) ArduPilot logs beside it (`GPSAlt`).
    pub gps_alt: Option<f64>,
    /// The height above ground PX4 logs with it (`ground_distance`, m).
    pub agl: Option<f64>,
}

/// The `orientation` of a rangefinder that looks down (MAV_SENSOR_ROTATION_PITCH_270, as
/// ArduPilot `RNGFND1_ORIENT` = 25 and PX4 `ROTATION_DOWNWARD_FACING` = 25 name it).
pub const ORIENTATION_DOWN: u8 = 25;

/// One rangefinder sample: ArduPilot `RFND`, PX4 `distance_sensor`, MAVLink `DISTANCE_SENSOR`
/// and `RANGEFINDER`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSample {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// The measured distance (m) along the sensor's axis.
    pub distance: f64,
    /// The sensor's shortest valid distance (m), when logged.
    pub min: Option<f64>,
    /// The sensor's longest valid distance (m), when logged.
    pub max: Option<f64>,
    /// Signal quality in percent (0 = no signal, 100 = best), `None` when unknown (PX4 −1,
    /// MAVLink 0) or not logged.
    pub quality: Option<f64>,
    /// The sensor's orientation (MAV_SENSOR_ORIENTATION; [`ORIENTATION_DOWN`] is down), when
    /// logged.
    pub orientation: Option<u8>,
    /// ArduPilot's `RFND.Stat` (0 not connected, 1 no data, 2 too close, 3 too far, 4 good),
    /// when logged.
    pub status: Option<u8>,
}

impl RangeSample {
    /// Whether the sensor looks down: orientation [`ORIENTATION_DOWN`], or not logged (then
    /// the autopilots' default, down, is assumed).
    pub fn downward(&self) -> bool {
        self.orientation.is_none_or(|o| o == ORIENTATION_DOWN)
    }
}

/// A flight mode the vehicle entered: ArduPilot `MODE`, PX4 `vehicle_status.nav_state`,
/// MAVLink `HEARTBEAT.custom_mode` of the autopilot. Only changes are kept: each entry holds
/// until the next one.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeChange {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// The mode's number as logged (ArduPilot's mode number, PX4's `nav_state`, MAVLink's
    /// `custom_mode`).
    pub number: u32,
    /// Its name (`LOITER`, `AUTO_MISSION`), or `mode 12` where the vehicle type (which names
    /// ArduPilot's numbers) is not known.
    pub name: String,
}

/// What the autopilot itself said about the vehicle: its land detector's state, or its arming.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub enum VehicleState {
    /// Landed: PX4 `vehicle_land_detected.landed`, ArduPilot `EV` 18 (LAND_COMPLETE).
    Landed,
    /// Maybe landed: PX4 `maybe_landed`, ArduPilot `EV` 17 (LAND_COMPLETE_MAYBE).
    MaybeLanded,
    /// Touching the ground, not landed yet: PX4 `ground_contact`.
    GroundContact,
    /// Not landed: PX4 with `landed`, `maybe_landed` and `ground_contact` all false, ArduPilot
    /// `EV` 28 (NOT_LANDED).
    InAir,
    /// Armed: ArduPilot `EV` 10 or `ARM.ArmState` 1, PX4 `vehicle_status.arming_state` 2,
    /// MAVLink `HEARTBEAT.base_mode` bit 128 (MAV_MODE_FLAG_SAFETY_ARMED).
    Armed,
    /// Disarmed: ArduPilot `EV` 11 or `ARM.ArmState` 0, PX4 `arming_state` 1 (standby) or 3
    /// (standby error), the MAVLink armed bit clear.
    Disarmed,
}

impl VehicleState {
    /// Whether this is an arming state (else a land detector's).
    pub fn is_arming(self) -> bool {
        matches!(self, VehicleState::Armed | VehicleState::Disarmed)
    }
}

impl fmt::Display for VehicleState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VehicleState::Landed => "landed",
            VehicleState::MaybeLanded => "maybe landed",
            VehicleState::GroundContact => "ground contact",
            VehicleState::InAir => "in the air",
            VehicleState::Armed => "armed",
            VehicleState::Disarmed => "disarmed",
        })
    }
}

/// A change of [`VehicleState`]: only changes are kept, separately for the land detector and
/// for the arming, each holding until the next of its kind.
#[derive(Debug, Clone, PartialEq)]
pub struct StateChange {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// The new state.
    pub state: VehicleState,
    /// The stream it came from (`vehicle_land_detected`, `EV`, `HEARTBEAT`).
    pub source: String,
}

/// The severity of a logged message, as MAVLink (`MAV_SEVERITY`) and PX4 number them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// 0–3: emergency, alert, critical, error.
    Error,
    /// 4: warning.
    Warning,
    /// 5–6: notice, info; and a message logged without a severity (ArduPilot `MSG`).
    Info,
    /// 7: debug.
    Debug,
}

impl Severity {
    /// From `MAV_SEVERITY` (0 emergency … 7 debug); `None` (not logged) is info.
    pub fn from_mav(level: Option<u8>) -> Severity {
        match level {
            Some(0..=3) => Severity::Error,
            Some(4) => Severity::Warning,
            Some(7..) => Severity::Debug,
            _ => Severity::Info,
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
            Severity::Debug => "debug",
        })
    }
}

/// One text message the autopilot logged: ArduPilot `MSG`, ULog logged strings (`L`/`C`
/// records), MAVLink `STATUSTEXT`.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// Time (s) from [`FlightLog::time_origin`].
    pub t: f64,
    /// `MAV_SEVERITY` as logged (0 emergency … 7 debug); `None` for ArduPilot `MSG`.
    pub level: Option<u8>,
    /// The text (trimmed, at most 200 characters).
    pub text: String,
}

impl LogMessage {
    /// The severity class of [`LogMessage::level`].
    pub fn severity(&self) -> Severity {
        Severity::from_mav(self.level)
    }
}

/// A kind of sample of a [`Stream`]: it has a time, and the stream says one thing about all of
/// its samples ([`Sample::Meta`]).
pub trait Sample: Copy {
    /// What the stream says about every one of its samples (the altitude's zero, the axes).
    type Meta: Clone + fmt::Debug + PartialEq;
    /// Time (s) from [`FlightLog::time_origin`].
    fn t(&self) -> f64;
    /// The same sample at time `t` (s).
    fn with_t(self, t: f64) -> Self;
}

/// What an altitude's zero is: the frame, and the zero in words (`EKF origin`, `home`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Datum {
    /// MSL, relative, standard atmosphere.
    pub frame: AltFrame,
    /// The zero in words.
    pub name: String,
    /// The altitude (m MSL) of the autopilot's local origin where the log gives it beside an
    /// estimate (PX4 `vehicle_local_position.ref_alt`, when it is the same on every row): the
    /// estimate's height above that origin is its value minus this. `None` elsewhere.
    pub origin_msl: Option<f64>,
}

/// One sensor or estimate of the log: its samples in time order and what they have in common.
#[derive(Debug, Clone, PartialEq)]
pub struct Stream<S: Sample> {
    /// Name, e.g. `GPS`, `BARO`, `IMU2`, `vehicle_air_data_0`, `SCALED_PRESSURE2`, `NKF1.PD`.
    pub name: String,
    /// Files the samples came from.
    pub sources: Vec<String>,
    /// What holds for every sample (see each sample type).
    pub meta: S::Meta,
    /// Samples, strictly increasing in `t`.
    pub samples: Vec<S>,
}

impl<S: Sample> Stream<S> {
    /// Sample count, span and rate.
    pub fn stats(&self) -> StreamStats {
        StreamStats::from_times(self.samples.iter().map(|s| s.t()))
    }
}

macro_rules! sample {
    ($($ty:ty => $meta:ty, $stream:ident, $what:literal;)*) => {$(
        impl Sample for $ty {
            type Meta = $meta;
            fn t(&self) -> f64 {
                self.t
            }
            fn with_t(self, t: f64) -> Self {
                Self { t, ..self }
            }
        }
        #[doc = $what]
        pub type $stream = Stream<$ty>;
    )*};
}

sample! {
    GpsSample => AltFrame, GpsStream, "One GPS receiver; `meta` is the altitude's frame (MSL for every autopilot format).";
    BaroSample => Datum, BaroStream, "One barometer; `meta` is the zero of its logged altitude (PX4 standard atmosphere, ArduPilot the ground calibration at boot).";
    AccelSample => AccelAxes, AccelStream, "One accelerometer (IMU); `meta` says which axes are real.";
    AttitudeSample => (), AttitudeStream, "The vehicle's attitude, from the best source in the set.";
    ReferenceSample => Datum, ReferenceStream, "The autopilot's own altitude estimate, to compare the fusion with; `meta` is its zero.";
    PhotoSample => (), PhotoStream, "The camera triggers of one message type (`CAM`, `TRIG`, `camera_capture_0`, `CAMERA_FEEDBACK`).";
    RangeSample => (), RangeStream, "One rangefinder (`RFND[0]`, `distance_sensor_0`, `DISTANCE_SENSOR`, `RANGEFINDER`).";
}

/// Sample count, span and rate of one stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamStats {
    /// Number of samples.
    pub samples: usize,
    /// First and last time (s), 0 when empty.
    pub first_t: f64,
    /// Last time (s).
    pub last_t: f64,
    /// Rate from the median sample interval (Hz), which gaps do not bias; `None` below 2 samples.
    pub rate_hz: Option<f64>,
    /// Longest interval between two samples (s).
    pub max_gap_s: f64,
}

impl StreamStats {
    /// Statistics of a sorted sequence of times.
    pub fn from_times(times: impl Iterator<Item = f64>) -> StreamStats {
        let t: Vec<f64> = times.collect();
        let dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let max_gap_s = dt.iter().copied().fold(0.0, f64::max);
        let rate_hz = units::median(&dt).filter(|&d| d > 0.0).map(|d| 1.0 / d);
        StreamStats {
            samples: t.len(),
            first_t: t.first().copied().unwrap_or(0.0),
            last_t: t.last().copied().unwrap_or(0.0),
            rate_hz,
            max_gap_s,
        }
    }

    /// `last_t − first_t` (s).
    pub fn duration(&self) -> f64 {
        self.last_t - self.first_t
    }
}

/// Everything read from a set of files.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightLog {
    /// One report per input file, in the order given.
    pub files: Vec<FileReport>,
    /// GPS receivers, primary first.
    pub gps: Vec<GpsStream>,
    /// Barometers, primary first.
    pub baro: Vec<BaroStream>,
    /// Accelerometers, primary first.
    pub accel: Vec<AccelStream>,
    /// Attitude from the best source found (see [`FlightLog::notes`] for the alternatives).
    pub attitude: Option<AttitudeStream>,
    /// The autopilot's own altitude estimates.
    pub reference: Vec<ReferenceStream>,
    /// The flight modes, in time order: each holds until the next (see [`ModeChange`]).
    pub modes: Vec<ModeChange>,
    /// The text messages the autopilot logged, in time order.
    pub messages: Vec<LogMessage>,
    /// The autopilot's land-detector and arming states, in time order (see [`StateChange`]).
    pub states: Vec<StateChange>,
    /// Camera triggers, one stream per message type.
    pub photos: Vec<PhotoStream>,
    /// Rangefinders, one stream per sensor.
    pub ranges: Vec<RangeStream>,
    /// Human-readable warnings: rows dropped (how many, where, why), files left out.
    pub warnings: Vec<String>,
    /// Informational lines: clock chosen, units detected, sources preferred.
    pub notes: Vec<String>,
    /// The clock all times are on.
    pub clock: Clock,
    /// What `t = 0` is, in seconds of [`FlightLog::clock`] (the earliest sample of any stream).
    pub time_origin: f64,
    /// Times (s from [`FlightLog::time_origin`]) where one input takes over a stream from
    /// another whose samples end before (the next tlog of a day): flight boundaries besides the
    /// long gaps ([`FlightLog::flights`]).
    pub breaks: Vec<f64>,
    /// The parameters a binary log holds (ArduPilot `PARM`, the ULog parameter section,
    /// MAVLink `PARAM_VALUE`), name → last value; empty for CSV exports.
    pub parameters: BTreeMap<String, f64>,
    /// The firmware a binary log names (`ArduCopter V3.4.6`, `PX4 <version>`), if any.
    pub firmware: Option<String>,
    /// The vehicle type or board a binary log names (`Copter`, `quadrotor`, `PX4_FMU_V5`), if
    /// any.
    pub vehicle: Option<String>,
}

/// Whether a parameter says where the autopilot's height comes from or how noisy it takes its
/// baro and GPS heights to be (ArduPilot EKF2/EKF3, PX4 EKF2).
pub fn is_height_parameter(name: &str) -> bool {
    const HEIGHT: [&str; 24] = [
        // ArduPilot EKF2
        "AHRS_EKF_TYPE",
        "EK2_ALT_SOURCE",
        "EK2_ALT_M_NSE",
        "EK2_GPS_TYPE",
        "EK2_HGT_DELAY",
        "EK2_HGT_I_GATE",
        "EK2_RNG_USE_HGT",
        // ArduPilot EKF3
        "EK3_SRC1_POSZ",
        "EK3_SRC2_POSZ",
        "EK3_SRC3_POSZ",
        "EK3_ALT_M_NSE",
        "EK3_HGT_DELAY",
        "EK3_RNG_USE_HGT",
        // PX4 EKF2
        "EKF2_HGT_MODE",
        "EKF2_HGT_REF",
        "EKF2_BARO_CTRL",
        "EKF2_BARO_NOISE",
        "EKF2_BARO_DELAY",
        "EKF2_GPS_CTRL",
        "EKF2_GPS_P_NOISE",
        "EKF2_GPS_DELAY",
        "EKF2_RNG_CTRL",
        "EKF2_AID_MASK",
        "EKF2_GPS_V_NOISE",
    ];
    HEIGHT.contains(&name)
}

impl FlightLog {
    /// A log with no files and no streams yet, on `clock` with times from `time_origin` (the
    /// readers start from it; so do the tests that build a synthetic flight).
    pub fn empty(clock: Clock, time_origin: f64) -> FlightLog {
        FlightLog {
            files: Vec::new(),
            gps: Vec::new(),
            baro: Vec::new(),
            accel: Vec::new(),
            attitude: None,
            reference: Vec::new(),
            modes: Vec::new(),
            messages: Vec::new(),
            states: Vec::new(),
            photos: Vec::new(),
            ranges: Vec::new(),
            warnings: Vec::new(),
            notes: Vec::new(),
            clock,
            time_origin,
            breaks: Vec::new(),
            parameters: BTreeMap::new(),
            firmware: None,
            vehicle: None,
        }
    }

    /// A plain-text report: streams with counts and rates, then the files, warnings and notes.
    pub fn report(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "clock: {}; t = 0 at {:.6} s",
            self.clock, self.time_origin
        );
        let mut line = |kind: &str, name: &str, st: StreamStats| {
            let rate = st.rate_hz.map_or("-".into(), |r| format!("{r:.1} Hz"));
            let _ = writeln!(
                s,
                "{kind:<9} {name:<34} {:>7} samples  {:>8.1} s  {rate:>9}  max gap {:.1} s",
                st.samples,
                st.duration(),
                st.max_gap_s
            );
        };
        for g in &self.gps {
            line("gps", &g.name, g.stats());
        }
        for b in &self.baro {
            line("baro", &b.name, b.stats());
        }
        for a in &self.accel {
            line("accel", &a.name, a.stats());
        }
        if let Some(a) = &self.attitude {
            line("attitude", &a.name, a.stats());
        }
        for r in &self.reference {
            line("reference", &r.name, r.stats());
        }
        for r in &self.ranges {
            line("range", &r.name, r.stats());
        }
        for p in &self.photos {
            line("photos", &p.name, p.stats());
        }
        s.push_str(&self.events_report());
        for f in &self.files {
            let _ = writeln!(
                s,
                "file {}: {:?}{} {} rows, streams [{}]{}",
                f.name,
                f.format,
                f.topic
                    .as_deref()
                    .map_or(String::new(), |t| format!(" ({t})")),
                f.rows,
                f.streams.join(", "),
                if f.notes.is_empty() {
                    String::new()
                } else {
                    format!("; {}", f.notes.join("; "))
                }
            );
        }
        if let Some(fw) = &self.firmware {
            let _ = writeln!(s, "firmware: {fw}");
        }
        if let Some(v) = &self.vehicle {
            let _ = writeln!(s, "vehicle: {v}");
        }
        if !self.parameters.is_empty() {
            let height: Vec<String> = self
                .parameters
                .iter()
                .filter(|(k, _)| is_height_parameter(k))
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            let _ = writeln!(
                s,
                "parameters: {} in the log; height source and noise: {}",
                self.parameters.len(),
                if height.is_empty() {
                    "none of them".to_owned()
                } else {
                    height.join(", ")
                }
            );
        }
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        s
    }
}
