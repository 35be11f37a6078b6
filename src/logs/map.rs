//! Column roles and the user's column map (`--map`, the page's mapping panel).

use super::*;

/// What a column of a generic table means (or, for the autopilot formats, only its unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The time axis (default unit s).
    Time,
    /// A GPS altitude (default m); each such column is one receiver.
    GpsAlt,
    /// GPS 1σ vertical accuracy (default m).
    GpsVacc,
    /// GPS fix type (≥ 3 = 3D fix).
    GpsFix,
    /// Static pressure (unit from the name or the magnitude).
    BaroPressure,
    /// A barometric altitude (default m).
    BaroAlt,
    /// Barometer temperature (default °C).
    Temperature,
    /// Body x specific force (default m/s², or guessed).
    AccelX,
    /// Body y specific force.
    AccelY,
    /// Body z specific force (about −1 g at rest).
    AccelZ,
    /// The autopilot's altitude estimate, up positive (default m).
    Reference,
    /// The autopilot's position estimate, **down** positive (NED `z`, `PD`), negated on reading.
    ReferenceDown,
    /// Roll (default rad, degrees when larger than 2π).
    Roll,
    /// Pitch.
    Pitch,
    /// Do not use this column.
    Ignore,
}

impl Role {
    /// The quantity a unit for this role must measure.
    pub fn quantity(self) -> Quantity {
        use Role::*;
        match self {
            Time => Quantity::Time,
            GpsAlt | GpsVacc | BaroAlt | Reference | ReferenceDown => Quantity::Length,
            BaroPressure => Quantity::Pressure,
            Temperature => Quantity::Temperature,
            AccelX | AccelY | AccelZ => Quantity::Acceleration,
            Roll | Pitch => Quantity::Angle,
            GpsFix | Ignore => Quantity::Dimensionless,
        }
    }

    /// The name used in column-map strings.
    pub fn keyword(self) -> &'static str {
        use Role::*;
        match self {
            Time => "time",
            GpsAlt => "gps_alt",
            GpsVacc => "gps_vacc",
            GpsFix => "gps_fix",
            BaroPressure => "baro_pressure",
            BaroAlt => "baro_alt",
            Temperature => "temperature",
            AccelX => "accel_x",
            AccelY => "accel_y",
            AccelZ => "accel_z",
            Reference => "reference",
            ReferenceDown => "reference_down",
            Roll => "roll",
            Pitch => "pitch",
            Ignore => "ignore",
        }
    }

    /// Every role, in the order the page's column-mapping panel lists them.
    pub const ALL: [Role; 15] = [
        Role::Time,
        Role::GpsAlt,
        Role::GpsVacc,
        Role::GpsFix,
        Role::BaroPressure,
        Role::BaroAlt,
        Role::Temperature,
        Role::AccelX,
        Role::AccelY,
        Role::AccelZ,
        Role::Reference,
        Role::ReferenceDown,
        Role::Roll,
        Role::Pitch,
        Role::Ignore,
    ];

    /// Parses a role keyword ([`Role::keyword`], case-insensitive; `pressure`, `temp`, `ref`,
    /// `vacc`, `fix` are accepted too).
    pub fn parse(text: &str) -> Option<Role> {
        let t = text.trim().to_ascii_lowercase().replace('-', "_");
        Role::ALL
            .into_iter()
            .find(|r| r.keyword() == t)
            .or(match t.as_str() {
                "t" | "timestamp" => Some(Role::Time),
                "gps" | "gps_altitude" => Some(Role::GpsAlt),
                "vacc" | "epv" => Some(Role::GpsVacc),
                "fix" | "fix_type" => Some(Role::GpsFix),
                "pressure" | "press" | "baro" => Some(Role::BaroPressure),
                "temp" => Some(Role::Temperature),
                "accz" | "acc_z" => Some(Role::AccelZ),
                "ref" | "ref_alt" => Some(Role::Reference),
                "ref_down" | "pd" => Some(Role::ReferenceDown),
                _ => None,
            })
    }
}

/// One user override: a column's role and, optionally, its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct MapEntry {
    /// The column header (matched ignoring ASCII case).
    pub column: String,
    /// What the column means.
    pub role: Role,
    /// Its unit, when the user gave one.
    pub unit: Option<Unit>,
}

/// User overrides of column roles and units.
///
/// In a generic table a mapped column takes the role and unit given, in place of the guess, and
/// mapping a column to [`Role::Time`] makes a file be read as a generic table. In the autopilot
/// formats only the unit of a column the reader uses is overridden (for example
/// `pressure=baro_pressure:Pa` for a `sensor_baro` log); [`Role::Ignore`] hides a column from
/// every reader.
///
/// ```
/// use altfuse::logs::{ColumnMap, Role, Unit};
/// let map: ColumnMap = "Alt=gps_alt:m, press=baro_pressure:hPa; time=time:ms".parse().unwrap();
/// assert_eq!(map.get("ALT").unwrap().role, Role::GpsAlt);
/// assert_eq!(map.get("press").unwrap().unit, Some(Unit::HPa));
/// assert!("press=baro_pressure:m".parse::<ColumnMap>().is_err()); // a length is not a pressure
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ColumnMap {
    /// The overrides, in the order given.
    pub entries: Vec<MapEntry>,
}

impl ColumnMap {
    /// No overrides: everything is detected.
    pub fn new() -> ColumnMap {
        ColumnMap::default()
    }

    /// Adds an override (builder style).
    pub fn with(mut self, column: &str, role: Role, unit: Option<Unit>) -> ColumnMap {
        self.entries.push(MapEntry {
            column: column.to_owned(),
            role,
            unit,
        });
        self
    }

    /// The override for a column, ignoring ASCII case (the last one given wins).
    pub fn get(&self, column: &str) -> Option<&MapEntry> {
        self.entries
            .iter()
            .rev()
            .find(|e| e.column.eq_ignore_ascii_case(column))
    }

    /// Parses `column=role[:unit]` entries separated by `,`, `;` or new lines.
    pub fn parse(spec: &str) -> Result<ColumnMap> {
        let mut map = ColumnMap::new();
        for item in spec.split([',', ';', '\n']) {
            let item = item.trim();
            if item.is_empty() {
                continue;
            }
            let bad = |why: String| Error::param("column map", item, why);
            let (column, rest) = item
                .split_once('=')
                .ok_or_else(|| bad("expected `column=role[:unit]`".into()))?;
            let (role_text, unit_text) = match rest.split_once(':') {
                Some((r, u)) => (r, Some(u)),
                None => (rest, None),
            };
            let role = Role::parse(role_text).ok_or_else(|| {
                let known: Vec<&str> = Role::ALL.iter().map(|r| r.keyword()).collect();
                bad(format!(
                    "unknown role `{}`; use one of {}",
                    role_text.trim(),
                    known.join(", ")
                ))
            })?;
            let unit = match unit_text {
                None => None,
                Some(u) => {
                    let unit: Unit = u.parse()?;
                    if unit.quantity() != role.quantity() {
                        return Err(bad(format!(
                            "unit `{unit}` is not a unit of {:?}, which `{}` needs",
                            role.quantity(),
                            role.keyword()
                        )));
                    }
                    Some(unit)
                }
            };
            if column.trim().is_empty() {
                return Err(bad("the column name is empty".into()));
            }
            map.entries.push(MapEntry {
                column: column.trim().to_owned(),
                role,
                unit,
            });
        }
        Ok(map)
    }
}

impl std::str::FromStr for ColumnMap {
    type Err = Error;
    fn from_str(s: &str) -> Result<ColumnMap> {
        ColumnMap::parse(s)
    }
}

/// At most this many tables' columns are listed when a map entry matches none.
const TABLES_LISTED: usize = 4;
/// At most this many columns of each of them.
const COLUMNS_LISTED: usize = 40;

/// Which entries of a column map some table of one read has a column for, and the first
/// tables' columns, so that an entry naming no column of any file is an error that lists the
/// columns there are ([`MapUse::check`]) instead of being ignored without a word.
pub(crate) struct MapUse<'m> {
    map: &'m ColumnMap,
    used: Vec<bool>,
    /// The first [`TABLES_LISTED`] tables: name, its first columns, and how many it has.
    seen: Vec<(String, Vec<String>, usize)>,
    tables: usize,
    /// Per entry, the closest column seen (at most two edits away): distance, column, table.
    near: Vec<Option<(usize, String, String)>>,
}

/// The Levenshtein distance of two short names, ignoring ASCII case; `None` when above `max`
/// (or a name is longer than 64 bytes).
fn distance(a: &str, b: &str, max: usize) -> Option<usize> {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() > 64 || b.len() > 64 || a.len().abs_diff(b.len()) > max {
        return None;
    }
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, &x) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &y) in b.iter().enumerate() {
            let sub = prev + usize::from(!x.eq_ignore_ascii_case(&y));
            prev = row[j + 1];
            row[j + 1] = sub.min(row[j] + 1).min(prev + 1);
        }
    }
    let d = row[b.len()];
    (d <= max).then_some(d)
}

impl<'m> MapUse<'m> {
    pub(crate) fn new(map: &'m ColumnMap) -> MapUse<'m> {
        MapUse {
            map,
            used: vec![false; map.entries.len()],
            seen: Vec::new(),
            tables: 0,
            near: vec![None; map.entries.len()],
        }
    }

    /// Records the columns of one table (a CSV file, or a binary log's message type).
    pub(crate) fn record(&mut self, table: &str, headers: &[String]) {
        if self.map.entries.is_empty() {
            return;
        }
        self.tables += 1;
        for ((used, near), e) in self
            .used
            .iter_mut()
            .zip(&mut self.near)
            .zip(&self.map.entries)
        {
            *used = *used || headers.iter().any(|h| h.eq_ignore_ascii_case(&e.column));
            if *used {
                continue;
            }
            for h in headers {
                let best = near.as_ref().map_or(2, |n| n.0 - 1);
                if let Some(d) = distance(&e.column, h, best) {
                    *near = Some((d, h.clone(), table.to_owned()));
                }
            }
        }
        if self.seen.len() < TABLES_LISTED {
            let shown = headers.iter().take(COLUMNS_LISTED).cloned().collect();
            self.seen.push((table.to_owned(), shown, headers.len()));
        }
    }

    /// An error naming the first entry that no table had a column for, and the columns the
    /// tables have; `Ok` when every entry matched one, or when no table was read at all (the
    /// read's own error then says why).
    pub(crate) fn check(&self) -> Result<()> {
        let Some((e, near)) = self
            .used
            .iter()
            .zip(&self.map.entries)
            .zip(&self.near)
            .find_map(|((&used, e), near)| (!used).then_some((e, near)))
        else {
            return Ok(());
        };
        if self.tables == 0 {
            return Ok(());
        }
        let entry = match e.unit {
            Some(u) => format!("{}={}:{u}", e.column, e.role.keyword()),
            None => format!("{}={}", e.column, e.role.keyword()),
        };
        let lists: Vec<String> = self
            .seen
            .iter()
            .map(|(name, cols, n)| {
                let more = n - cols.len();
                let cols: Vec<String> = cols.iter().map(|c| format!("`{c}`")).collect();
                let more = if more > 0 {
                    format!(" and {more} more")
                } else {
                    String::new()
                };
                format!("{name} has {}{more}", cols.join(", "))
            })
            .collect();
        let others = self.tables - self.seen.len();
        let others = if others > 0 {
            format!("; and {others} more tables")
        } else {
            String::new()
        };
        let near = match near {
            Some((_, column, table)) => format!(" (did you mean `{column}`, in {table}?)"),
            None => String::new(),
        };
        Err(Error::param(
            "column map",
            format!("`{entry}`"),
            format!(
                "no column named `{}` (ignoring case) in the files read{near}: {}{others}",
                e.column,
                lists.join("; ")
            ),
        ))
    }
}
