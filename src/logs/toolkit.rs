//! The readers' shared toolkit: the raw stream a reader hands over ([`Raw`]: named fields, time
//! axes, line numbers), and the reading context ([`Ctx`]: columns by name, units, notes).

use super::*;

/// What a raw stream is (the order streams of one set sort in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Kind {
    Gps,
    GpsVacc,
    Baro,
    Accel,
    Attitude,
    Reference,
}

/// The named fields a reader hands over, one column per quantity, in SI units, NaN where a row
/// has no value. Which are required and which optional is said by [`Fields::required`].
#[derive(Debug, Clone)]
pub(crate) enum Fields {
    /// A GPS receiver.
    Gps {
        /// Altitude (m, up).
        alt: Vec<f64>,
        /// Reported 1σ vertical accuracy (m); optional.
        vacc: Vec<f64>,
        /// 1 with at least a 3D fix, else 0.
        fix_ok: Vec<f64>,
    },
    /// A GPS vertical accuracy (m) logged in its own message, joined to the receiver named in
    /// [`Raw::join`].
    GpsVacc { vacc: Vec<f64> },
    /// A barometer: at least one of pressure and altitude.
    Baro {
        /// Static pressure (Pa).
        pressure: Vec<f64>,
        /// The barometric altitude the autopilot logged (m, up).
        alt: Vec<f64>,
        /// Sensor temperature (°C); optional.
        temp_c: Vec<f64>,
    },
    /// An accelerometer: specific force in body FRD axes (m/s²); x and y are required only with
    /// [`AccelAxes::Xyz`].
    Accel {
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        axes: AccelAxes,
    },
    /// Roll and pitch (rad).
    Attitude { roll: Vec<f64>, pitch: Vec<f64> },
    /// The autopilot's altitude estimate (m, up).
    Reference { alt: Vec<f64> },
}

/// The GPS altitudes a UAV can report (m): from below the Dead Sea to above any survey flight.
pub(crate) const GPS_ALT_RANGE_M: (f64, f64) = (-500.0, 10_000.0);
/// The static pressures a UAV can measure (Pa): about 30 km altitude to a deep mine.
pub(crate) const PRESSURE_RANGE_PA: (f64, f64) = (1_000.0, 110_000.0);

/// One row of a raw stream once it is on the chosen clock: the time and up to three values in
/// the order of [`Fields::columns`].
pub(crate) type Row = (f64, [f64; 3]);

impl Fields {
    /// Which kind of stream these are.
    pub fn kind(&self) -> Kind {
        match self {
            Fields::Gps { .. } => Kind::Gps,
            Fields::GpsVacc { .. } => Kind::GpsVacc,
            Fields::Baro { .. } => Kind::Baro,
            Fields::Accel { .. } => Kind::Accel,
            Fields::Attitude { .. } => Kind::Attitude,
            Fields::Reference { .. } => Kind::Reference,
        }
    }

    /// The columns in one fixed order per kind, for the row-wise checks of combining (the only
    /// place that order is written down, with [`Fields::required`] and the `*_sample`
    /// conversions below).
    pub fn columns(&self) -> [&[f64]; 3] {
        match self {
            Fields::Gps { alt, vacc, fix_ok } => [alt, vacc, fix_ok],
            Fields::GpsVacc { vacc } => [vacc, &[], &[]],
            Fields::Baro {
                pressure,
                alt,
                temp_c,
            } => [pressure, alt, temp_c],
            Fields::Accel { x, y, z, .. } => [x, y, z],
            Fields::Attitude { roll, pitch } => [roll, pitch, &[]],
            Fields::Reference { alt } => [alt, &[], &[]],
        }
    }

    /// Whether a row with these values (in [`Fields::columns`] order, NaN for none) has what the
    /// stream needs.
    pub fn required(&self, v: &[f64; 3]) -> bool {
        match self {
            Fields::Gps { .. } | Fields::GpsVacc { .. } | Fields::Reference { .. } => {
                !v[0].is_nan()
            }
            Fields::Baro { .. } => !(v[0].is_nan() && v[1].is_nan()),
            Fields::Accel { axes, .. } => {
                !v[2].is_nan() && (*axes == AccelAxes::ZOnly || !(v[0].is_nan() || v[1].is_nan()))
            }
            Fields::Attitude { .. } => !(v[0].is_nan() || v[1].is_nan()),
        }
    }

    /// Why a row with these values is not a plausible measurement, when it is not: a GPS
    /// altitude outside −500…10 000 m (an altitude in mm, ft or cm, or a corrupt one), a 3D fix
    /// reporting exactly 0 m (a receiver with no altitude yet), a pressure outside 1–110 kPa.
    pub fn implausible(&self, v: &[f64; 3]) -> Option<&'static str> {
        match self {
            Fields::Gps { .. } => {
                if !(GPS_ALT_RANGE_M.0..=GPS_ALT_RANGE_M.1).contains(&v[0]) {
                    Some("GPS altitude outside −500…10 000 m (in mm, cm or ft, or corrupt?)")
                } else if v[0] == 0.0 && v[2] == 1.0 {
                    Some("a 3D fix with an altitude of exactly 0 m (no altitude yet)")
                } else {
                    None
                }
            }
            Fields::Baro { .. }
                if v[0].is_finite()
                    && !(PRESSURE_RANGE_PA.0..=PRESSURE_RANGE_PA.1).contains(&v[0]) =>
            {
                Some("pressure outside 1–110 kPa (another unit in the column?)")
            }
            _ => None,
        }
    }

    /// The same fields with every column passed through `f`.
    fn map(&self, f: impl Fn(&[f64]) -> Vec<f64>) -> Fields {
        match self {
            Fields::Gps { alt, vacc, fix_ok } => Fields::Gps {
                alt: f(alt),
                vacc: f(vacc),
                fix_ok: f(fix_ok),
            },
            Fields::GpsVacc { vacc } => Fields::GpsVacc { vacc: f(vacc) },
            Fields::Baro {
                pressure,
                alt,
                temp_c,
            } => Fields::Baro {
                pressure: f(pressure),
                alt: f(alt),
                temp_c: f(temp_c),
            },
            Fields::Accel { x, y, z, axes } => Fields::Accel {
                x: f(x),
                y: f(y),
                z: f(z),
                axes: *axes,
            },
            Fields::Attitude { roll, pitch } => Fields::Attitude {
                roll: f(roll),
                pitch: f(pitch),
            },
            Fields::Reference { alt } => Fields::Reference { alt: f(alt) },
        }
    }
}

fn opt(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A GPS row as a sample at time `t`.
pub(crate) fn gps_sample(t: f64, [alt, vacc, fix]: [f64; 3]) -> GpsSample {
    GpsSample {
        t,
        alt,
        vacc: opt(vacc),
        fix_ok: fix == 1.0,
    }
}

/// A baro row as a sample at time `t`.
pub(crate) fn baro_sample(t: f64, [pressure, alt, temp]: [f64; 3]) -> BaroSample {
    BaroSample {
        t,
        pressure_pa: opt(pressure),
        alt_m: opt(alt),
        temp_c: opt(temp),
    }
}

/// An accelerometer row as a sample at time `t` (x and y are 0 without them).
pub(crate) fn accel_sample(t: f64, [x, y, z]: [f64; 3], axes: AccelAxes) -> AccelSample {
    AccelSample {
        t,
        body: match axes {
            AccelAxes::Xyz => [x, y, z],
            AccelAxes::ZOnly => [0.0, 0.0, z],
        },
    }
}

/// An attitude row as a sample at time `t`.
pub(crate) fn attitude_sample(t: f64, [roll, pitch, _]: [f64; 3]) -> AttitudeSample {
    AttitudeSample { t, roll, pitch }
}

/// A reference row as a sample at time `t`.
pub(crate) fn reference_sample(t: f64, [alt, _, _]: [f64; 3]) -> ReferenceSample {
    ReferenceSample { t, alt }
}

/// The largest sensor instance number a log may give (ArduPilot numbers them from 0, at most a
/// handful of each kind).
pub(crate) const MAX_INSTANCE: u8 = 15;

/// A time axis of a raw stream, in s on one clock; NaN where a row has no valid time.
#[derive(Debug, Clone)]
pub(crate) struct TimeAxis {
    pub clock: Clock,
    /// Description for messages, e.g. `TimeUS (µs since boot)`.
    pub column: String,
    pub t: Vec<f64>,
}

/// A stream as a reader produces it: columns in SI units, NaN for missing values, one line
/// number per row, one or more time axes in order of preference.
#[derive(Debug, Clone)]
pub(crate) struct Raw {
    pub name: String,
    /// Lower sorts first among streams of the same kind (0 = primary sensor / best source).
    pub priority: u8,
    pub times: Vec<TimeAxis>,
    pub lines: Vec<u64>,
    pub fields: Fields,
    pub frame: AltFrame,
    pub datum: String,
    /// [`super::Datum::origin_msl`].
    pub origin_msl: Option<f64>,
    pub join: Option<String>,
    /// Rows a reader already knows to be invalid, with the reason (empty: none).
    pub marks: Vec<Option<&'static str>>,
}

impl Raw {
    /// A stream named `name` of `fields`, read from the rows on `lines`.
    pub fn new(name: impl Into<String>, lines: Vec<u64>, fields: Fields) -> Raw {
        Raw {
            name: name.into(),
            priority: 0,
            times: Vec::new(),
            lines,
            fields,
            frame: AltFrame::Unknown,
            datum: String::new(),
            origin_msl: None,
            join: None,
            marks: Vec::new(),
        }
    }

    /// Which kind of stream it is.
    pub fn kind(&self) -> Kind {
        self.fields.kind()
    }

    /// Frees the columns, times, lines and marks, keeping what names and types the stream:
    /// combining calls it once the rows are on the clock (they are all it reads after that),
    /// so a log's columns and its rows are not both held to the end (peak memory).
    pub fn drop_columns(&mut self) {
        self.times = Vec::new();
        self.lines = Vec::new();
        self.marks = Vec::new();
        let columns: Vec<&mut Vec<f64>> = match &mut self.fields {
            Fields::Gps { alt, vacc, fix_ok } => vec![alt, vacc, fix_ok],
            Fields::GpsVacc { vacc } => vec![vacc],
            Fields::Baro {
                pressure,
                alt,
                temp_c,
            } => vec![pressure, alt, temp_c],
            Fields::Accel { x, y, z, .. } => vec![x, y, z],
            Fields::Attitude { roll, pitch } => vec![roll, pitch],
            Fields::Reference { alt } => vec![alt],
        };
        for c in columns {
            *c = Vec::new();
        }
    }

    /// Marks the rows where `bad` is true as invalid for `reason` (they are dropped and counted).
    pub fn mark(mut self, bad: &[bool], reason: &'static str) -> Raw {
        if self.marks.is_empty() {
            self.marks = vec![None; self.lines.len()];
        }
        for (m, &b) in self.marks.iter_mut().zip(bad) {
            if b && m.is_none() {
                *m = Some(reason);
            }
        }
        self
    }

    pub fn time(mut self, axis: TimeAxis) -> Raw {
        self.times.push(axis);
        self
    }

    pub fn frame(mut self, frame: AltFrame, datum: &str) -> Raw {
        self.frame = frame;
        self.datum = datum.to_owned();
        self
    }

    pub fn priority(mut self, p: u8) -> Raw {
        self.priority = p;
        self
    }

    /// The rows at the (increasing) indices `rows`.
    fn select_rows(&self, rows: &[usize]) -> Raw {
        let pick = |v: &[f64]| -> Vec<f64> { rows.iter().map(|&i| v[i]).collect() };
        Raw {
            times: self
                .times
                .iter()
                .map(|a| TimeAxis {
                    clock: a.clock.clone(),
                    column: a.column.clone(),
                    t: pick(&a.t),
                })
                .collect(),
            lines: rows.iter().map(|&i| self.lines[i]).collect(),
            fields: self.fields.map(pick),
            marks: if self.marks.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&i| self.marks[i]).collect()
            },
            ..self.clone()
        }
    }

    /// Splits by an instance column (ArduPilot `I`, `C`): one stream per distinct value, named
    /// `NAME[i]`; a single instance keeps the plain name. In one pass over the rows (linear in
    /// them, whatever the number of instances). An instance outside 0–[`MAX_INSTANCE`] (no
    /// autopilot has more sensors of one kind) marks its row invalid instead of making a stream.
    pub fn split_instances(mut self, instance: &[f64]) -> Vec<Raw> {
        let valid = |v: f64| v.is_finite() && (0.0..=f64::from(MAX_INSTANCE)).contains(&v.trunc());
        let bad: Vec<bool> = instance
            .iter()
            .map(|&v| v.is_finite() && !valid(v))
            .collect();
        if bad.iter().any(|&b| b) {
            self = self.mark(&bad, "instance number outside 0–15");
        }
        let mut groups: [Vec<usize>; MAX_INSTANCE as usize + 1] = Default::default();
        for (i, &v) in instance.iter().enumerate() {
            if valid(v) {
                groups[v.trunc() as usize].push(i);
            }
        }
        if groups.iter().filter(|g| !g.is_empty()).count() <= 1 {
            return vec![self];
        }
        // The marked rows go with the first instance, so that they are counted and reported
        // (with their lines) where the stream's dropped rows are.
        let marked: Vec<usize> = (0..bad.len()).filter(|&i| bad[i]).collect();
        if let Some(first) = groups.iter_mut().find(|g| !g.is_empty()) {
            first.extend(marked);
            first.sort_unstable();
        }
        groups
            .iter()
            .enumerate()
            .filter(|(_, rows)| !rows.is_empty())
            .map(|(id, rows)| {
                let mut r = self.select_rows(rows);
                r.name = format!("{}[{id}]", self.name);
                r.join = self.join.as_ref().map(|j| format!("{j}[{id}]"));
                r.priority = self.priority.saturating_add(id as u8);
                r
            })
            .collect()
    }
}

/// A vector of `n` NaNs, for a value a format does not log.
pub(crate) fn nan(n: usize) -> Vec<f64> {
    vec![f64::NAN; n]
}

/// Columns read by [`Ctx::pick`], addressed by their position in the list of names.
pub(crate) struct Picked {
    pub cols: Columns,
    /// Header index of each name, `None` when absent.
    pub idx: Vec<Option<usize>>,
    slots: Vec<Option<usize>>,
}

impl Picked {
    /// Whether the k-th name was found.
    pub fn has(&self, k: usize) -> bool {
        self.slots[k].is_some()
    }

    /// The k-th column's values (moved out; a second call gives NaNs), or NaNs when absent.
    pub fn take(&mut self, k: usize) -> Vec<f64> {
        let n = self.cols.rows();
        match self.slots[k] {
            Some(s) => {
                let v = std::mem::take(&mut self.cols.values[s]);
                if v.len() == n {
                    v
                } else {
                    nan(n)
                }
            }
            None => nan(n),
        }
    }

    /// The k-th column's values by reference (empty when absent).
    pub fn get(&self, k: usize) -> &[f64] {
        match self.slots[k] {
            Some(s) => &self.cols.values[s],
            None => &[],
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.cols.rows()
    }

    /// The row line numbers.
    pub fn lines(&self) -> Vec<u64> {
        self.cols.lines.clone()
    }
}

/// What a reader needs: the table, the user's map, and the report to fill.
pub(crate) struct Ctx<'t, 'a> {
    pub table: &'t Table<'a>,
    pub map: &'t ColumnMap,
    pub report: FileReport,
}

impl<'t, 'a> Ctx<'t, 'a> {
    /// Index of the column with exactly this name, unless the map says to ignore it.
    pub fn col(&self, name: &str) -> Option<usize> {
        let i = self.table.find(name)?;
        match self.map.get(name) {
            Some(e) if e.role == Role::Ignore => None,
            _ => Some(i),
        }
    }

    /// Reads the given columns as numbers.
    pub fn read(&mut self, cols: &[usize]) -> Result<Columns> {
        let specs: Vec<(usize, CellKind)> = cols.iter().map(|&c| (c, CellKind::Number)).collect();
        self.read_kinds(&specs)
    }

    /// Reads the given columns with the given cell kinds.
    pub fn read_kinds(&mut self, specs: &[(usize, CellKind)]) -> Result<Columns> {
        let c = self.table.read(specs)?;
        self.report.rows = c.rows();
        if c.rows() == 0 {
            return Err(Error::input(
                self.table.name,
                Some(2),
                None,
                "no data rows after the header",
            ));
        }
        if c.short_rows > 0 {
            let lines: Vec<String> = c.short_lines.iter().map(u64::to_string).collect();
            self.report.notes.push(format!(
                "{} {} fewer cells than the header (line{} {}{}); the missing cells read as empty",
                c.short_rows,
                if c.short_rows == 1 {
                    "row has"
                } else {
                    "rows have"
                },
                if c.short_rows == 1 { "" } else { "s" },
                lines.join(", "),
                if c.short_rows > lines.len() {
                    ", …"
                } else {
                    ""
                }
            ));
        }
        Ok(c)
    }

    /// Converts a column to SI in place and records its use. The unit is the map's when the
    /// map gives one of the right quantity, else `unit` (from `source`).
    pub fn convert(
        &mut self,
        values: &mut [f64],
        col: usize,
        used_as: &str,
        unit: Unit,
        source: UnitSource,
    ) -> Unit {
        let name = &self.table.headers[col];
        let (unit, source) = match self.map.get(name).and_then(|e| e.unit) {
            Some(u) if u.quantity() == unit.quantity() => (u, UnitSource::ColumnMap),
            _ => (unit, source),
        };
        unit.convert_in_place(values);
        self.report.columns.push(ColumnUse {
            column: name.clone(),
            used_as: used_as.to_owned(),
            unit,
            unit_source: source,
        });
        unit
    }

    /// A time axis from a column already converted to seconds.
    pub fn time_axis(&mut self, clock: Clock, col: usize, unit: Unit, t: Vec<f64>) -> TimeAxis {
        let column = format!("{} ({unit}, {clock})", self.table.headers[col]);
        if !self.report.time_columns.contains(&column) {
            self.report.time_columns.push(column.clone());
        }
        TimeAxis { clock, column, t }
    }

    /// A time axis from a raw time column: converts it and records it.
    pub fn time_column(
        &mut self,
        mut values: Vec<f64>,
        col: usize,
        clock: Clock,
        unit: Unit,
        source: UnitSource,
    ) -> TimeAxis {
        let unit = self.convert(&mut values, col, "time", unit, source);
        self.time_axis(clock, col, unit, values)
    }

    /// The `timestamp` column of a mavlogdump CSV (s) as a Unix-time axis, if present and
    /// plausible (after 1973).
    pub fn epoch_axis(&mut self, values: Vec<f64>, col: Option<usize>) -> Option<TimeAxis> {
        let col = col?;
        if units::median(&values)? < 1.0e8 {
            return None;
        }
        Some(self.time_column(values, col, Clock::UnixEpoch, Unit::S, UnitSource::Format))
    }

    /// Records that a column is used without a unit conversion (codes, quaternions).
    pub fn record(&mut self, col: usize, used_as: &str) {
        self.convert(&mut [], col, used_as, Unit::One, UnitSource::Format);
    }

    /// Reads the columns with these names (those that exist and are not ignored).
    pub fn pick(&mut self, names: &[&str]) -> Result<Picked> {
        let idx: Vec<Option<usize>> = names.iter().map(|n| self.col(n)).collect();
        let present: Vec<usize> = idx.iter().flatten().copied().collect();
        let cols = self.read(&present)?;
        let mut k = 0;
        let slots = idx
            .iter()
            .map(|i| {
                i.map(|_| {
                    k += 1;
                    k - 1
                })
            })
            .collect();
        Ok(Picked { cols, idx, slots })
    }

    /// Takes the k-th picked column converted to SI (NaNs when absent) and records its use.
    pub fn take(
        &mut self,
        p: &mut Picked,
        k: usize,
        used_as: &str,
        unit: Unit,
        source: UnitSource,
    ) -> Vec<f64> {
        let mut v = p.take(k);
        if let Some(col) = p.idx[k] {
            self.convert(&mut v, col, used_as, unit, source);
        }
        v
    }

    pub fn note(&mut self, text: impl Into<String>) {
        self.report.notes.push(text.into());
    }
}
