//! The DAQ's register map, read from TOML: the Modbus slave, the link, the valve command's
//! holding register and the input registers of the five sensors, each with its raw type
//! and its scale to SI units. `scripts/daq/rig-map.toml` is the documented example.
//!
//! A map that cannot be used is an error naming the file, the line, the field and what
//! would be right ([`MapError`]).

use std::fmt;
use std::path::Path;

use serde::Deserialize;

/// The raw type of a 16-bit register.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawType {
    /// Signed, two's complement: -32768..=32767.
    I16,
    /// Unsigned: 0..=65535.
    U16,
}

impl RawType {
    /// The range of counts, as integers.
    pub fn range(self) -> (i32, i32) {
        match self {
            RawType::I16 => (i16::MIN as i32, i16::MAX as i32),
            RawType::U16 => (0, u16::MAX as i32),
        }
    }
    /// The count a register's bits stand for.
    pub fn count(self, raw: u16) -> i32 {
        match self {
            RawType::I16 => raw as i16 as i32,
            RawType::U16 => raw as i32,
        }
    }
    /// The register bits of a count, saturated to the type's range.
    pub fn bits(self, count: i64) -> u16 {
        let (lo, hi) = self.range();
        let c = count.clamp(lo as i64, hi as i64);
        match self {
            RawType::I16 => c as i16 as u16,
            RawType::U16 => c as u16,
        }
    }
    fn name(self) -> &'static str {
        match self {
            RawType::I16 => "i16",
            RawType::U16 => "u16",
        }
    }
}

/// The valve command: one holding register, written every sample.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveRegister {
    /// Holding register address.
    pub register: u16,
    /// Raw type of the register.
    #[serde(rename = "type")]
    pub kind: RawType,
    /// Volts per count of the valve amplifier's DAC.
    pub volt_per_count: f64,
    /// The raw value of 0 V, the valve's null (e.g. 32768 for an offset-binary u16 DAC).
    pub null_raw: i32,
    /// The command range is ±`limit_v` volts; commands are saturated to it.
    pub limit_v: f64,
}

impl ValveRegister {
    /// The register bits of a command in volts (rounded to the nearest count, saturated).
    pub fn raw_of(&self, volts: f64) -> u16 {
        let v = volts.clamp(-self.limit_v, self.limit_v);
        self.kind
            .bits(self.null_raw as i64 + (v / self.volt_per_count).round() as i64)
    }
    /// The command in volts that register bits stand for.
    pub fn volts_of(&self, raw: u16) -> f64 {
        (self.kind.count(raw) - self.null_raw) as f64 * self.volt_per_count
    }
    /// The register bits of the null command (0 V).
    pub fn null_bits(&self) -> u16 {
        self.kind.bits(self.null_raw as i64)
    }
}

/// A sensor: one input register; `SI = count * scale + offset`, valid in `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorRegister {
    /// Input register address.
    pub register: u16,
    /// Raw type of the register.
    #[serde(rename = "type")]
    pub kind: RawType,
    /// SI units (m, N or Pa) per count.
    pub scale: f64,
    /// The SI value of count 0.
    pub offset: f64,
    /// The lowest valid reading, SI units; a reading below it is a fault.
    pub min: f64,
    /// The highest valid reading, SI units; a reading above it is a fault.
    pub max: f64,
}

impl SensorRegister {
    /// The reading, in SI units, of register bits.
    pub fn si_of(&self, raw: u16) -> f64 {
        self.kind.count(raw) as f64 * self.scale + self.offset
    }
    /// The register bits of a reading (nearest count, saturated to the raw type's range as
    /// an ADC saturates). Used by the emulator of `hydrac rig serve`.
    pub fn raw_of(&self, si: f64) -> u16 {
        let c = ((si - self.offset) / self.scale).round();
        let c = if c.is_finite() { c as i64 } else { 0 };
        self.kind.bits(c)
    }
}

/// The sensors in the order of their signals: position `x`, force `f`, pressures `p_s`,
/// `p_i`, `p_o` (velocity `v` is no register: it is the backward difference of `x`).
pub const SENSOR_FIELDS: [&str; 5] = ["position", "force", "p_s", "p_i", "p_o"];
/// The SI unit of each sensor in [`SENSOR_FIELDS`].
pub const SENSOR_UNITS: [&str; 5] = ["m", "N", "Pa", "Pa", "Pa"];

/// The register map of the rig's DAQ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegisterMap {
    /// Modbus slave id of the DAQ, 1..=247.
    pub slave_id: u8,
    /// Baud rate of the serial line (8 data bits, no parity, 1 stop bit).
    pub baud: u32,
    /// How long the master waits for each answer, ms; a later answer is a fault.
    pub timeout_ms: u64,
    /// The DAQ's conversion period, s: it refreshes its input registers this often. A
    /// scenario's sample time must be at least this long.
    pub period_s: f64,
    /// Consecutive samples whose tick was already past when the command had been written
    /// that end the run with a fault.
    pub max_missed_deadlines: u32,
    /// The valve command.
    pub valve: ValveRegister,
    /// Piston position, m.
    pub position: SensorRegister,
    /// Force sensor, N.
    pub force: SensorRegister,
    /// Supply pressure, Pa.
    pub p_s: SensorRegister,
    /// Pressure of the inlet (cap-end) chamber, Pa.
    pub p_i: SensorRegister,
    /// Pressure of the outlet (rod-end) chamber, Pa.
    pub p_o: SensorRegister,
}

/// A register map that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct MapError {
    /// The map's file.
    pub file: String,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// The field, as `table.key` (or `key` at the top level); empty for syntax errors.
    pub field: String,
    /// What is wrong and what would be right.
    pub message: String,
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "register map {}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for MapError {}

/// The 1-based line of `key` in `[table]` (top level when `table` is empty), or of the
/// table's header when the key is absent.
fn find_line(src: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut header = None;
    for (i, line) in src.lines().enumerate() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix('[') {
            current = rest.split(']').next().unwrap_or("").trim().to_string();
            if current == table {
                header = Some(i + 1);
            }
            continue;
        }
        if current == table {
            if let Some(rest) = t.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some(i + 1);
                }
            }
        }
    }
    header
}

impl RegisterMap {
    /// Reads and checks the map in `path`.
    pub fn load(path: &Path) -> Result<Self, MapError> {
        let file = path.display().to_string();
        let src = std::fs::read_to_string(path).map_err(|e| MapError {
            file: file.clone(),
            line: None,
            field: String::new(),
            message: format!("cannot read it: {e}"),
        })?;
        Self::parse(&file, &src)
    }

    /// Parses and checks the map text `src`; `file` names it in errors.
    pub fn parse(file: &str, src: &str) -> Result<Self, MapError> {
        let map: RegisterMap = toml::from_str(src).map_err(|e| {
            let line = e
                .span()
                .map(|s| src[..s.start.min(src.len())].matches('\n').count() + 1);
            MapError {
                file: file.to_string(),
                line,
                field: String::new(),
                message: format!(
                    "{} (the fields are documented in scripts/daq/rig-map.toml)",
                    e.message().trim_end()
                ),
            }
        })?;
        map.check().map_err(|(table, key, message)| MapError {
            file: file.to_string(),
            line: find_line(src, table, key),
            field: if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            },
            message,
        })?;
        Ok(map)
    }

    /// The sensors in the order of [`SENSOR_FIELDS`].
    pub fn sensors(&self) -> [&SensorRegister; 5] {
        [&self.position, &self.force, &self.p_s, &self.p_i, &self.p_o]
    }

    /// The first input register and the count one read must cover to get every sensor.
    pub fn input_span(&self) -> (u16, u16) {
        let regs = self.sensors().map(|s| s.register);
        let lo = regs.iter().copied().min().unwrap_or(0);
        let hi = regs.iter().copied().max().unwrap_or(0);
        (lo, hi - lo + 1)
    }

    /// The semantic checks; an error is (table, key, message).
    fn check(&self) -> Result<(), (&'static str, &'static str, String)> {
        if !(1..=247).contains(&self.slave_id) {
            return Err((
                "",
                "slave_id",
                format!(
                    "{} is not a Modbus RTU slave address; use 1..=247",
                    self.slave_id
                ),
            ));
        }
        if self.baud == 0 {
            return Err(("", "baud", "must be > 0, e.g. 115200".into()));
        }
        if !(1..=10_000).contains(&self.timeout_ms) {
            return Err((
                "",
                "timeout_ms",
                format!(
                    "{} ms is outside 1..=10000 ms; a few ms more than one exchange takes (e.g. 50)",
                    self.timeout_ms
                ),
            ));
        }
        if !(self.period_s.is_finite() && (1e-4..=1.0).contains(&self.period_s)) {
            return Err((
                "",
                "period_s",
                format!(
                    "{} s is outside 0.0001..=1 s (the DAQ's conversion period, e.g. 0.001)",
                    self.period_s
                ),
            ));
        }
        let v = &self.valve;
        let (lo, hi) = v.kind.range();
        if !(lo..=hi).contains(&v.null_raw) {
            return Err((
                "valve",
                "null_raw",
                format!(
                    "{} is outside the {} range {lo}..={hi}",
                    v.null_raw,
                    v.kind.name()
                ),
            ));
        }
        if !(v.volt_per_count.is_finite() && v.volt_per_count != 0.0) {
            return Err((
                "valve",
                "volt_per_count",
                format!(
                    "{} must be finite and non-zero (e.g. 10 V / 32768 = 0.000305)",
                    v.volt_per_count
                ),
            ));
        }
        if !(v.limit_v.is_finite() && v.limit_v > 0.0) {
            return Err((
                "valve",
                "limit_v",
                format!("{} must be finite and > 0 V", v.limit_v),
            ));
        }
        let span = (v.limit_v / v.volt_per_count.abs()).round() as i64;
        let (a, b) = (v.null_raw as i64 - span, v.null_raw as i64 + span);
        if a < lo as i64 || b > hi as i64 {
            return Err((
                "valve",
                "limit_v",
                format!(
                    "±{} V needs counts {a}..={b}, outside the {} range {lo}..={hi}; lower limit_v or raise volt_per_count",
                    v.limit_v,
                    v.kind.name()
                ),
            ));
        }
        for (name, (s, unit)) in SENSOR_FIELDS
            .iter()
            .zip(self.sensors().into_iter().zip(SENSOR_UNITS))
        {
            let name: &'static str = name;
            if !(s.scale.is_finite() && s.scale != 0.0) {
                return Err((
                    name,
                    "scale",
                    format!("{} must be finite and non-zero ({unit} per count)", s.scale),
                ));
            }
            if !s.offset.is_finite() {
                return Err((name, "offset", format!("{} must be finite", s.offset)));
            }
            if !(s.min.is_finite() && s.max.is_finite() && s.min < s.max) {
                return Err((
                    name,
                    "max",
                    format!(
                        "the valid range min = {} .. max = {} {unit} must be finite with min < max",
                        s.min, s.max
                    ),
                ));
            }
            let (lo, hi) = s.kind.range();
            let reach = [lo, hi].map(|c| c as f64 * s.scale + s.offset);
            let (r0, r1) = (reach[0].min(reach[1]), reach[0].max(reach[1]));
            if s.min < r0 || s.max > r1 {
                return Err((
                    name,
                    "scale",
                    format!(
                        "a {} register with scale {} and offset {} reads {r0}..{r1} {unit}, which does not cover min..max = {}..{} {unit}",
                        s.kind.name(),
                        s.scale,
                        s.offset,
                        s.min,
                        s.max
                    ),
                ));
            }
        }
        let regs = self.sensors().map(|s| s.register);
        for i in 0..5 {
            for j in 0..i {
                if regs[i] == regs[j] {
                    return Err((
                        SENSOR_FIELDS[i],
                        "register",
                        format!(
                            "input register {} is also [{}]'s; every sensor needs its own",
                            regs[i], SENSOR_FIELDS[j]
                        ),
                    ));
                }
            }
        }
        let (start, count) = self.input_span();
        if count > super::modbus::MAX_READ_REGISTERS {
            return Err((
                "p_o",
                "register",
                format!(
                    "the sensors span input registers {start}..{} ({count} registers); one read covers at most {}: place them closer together",
                    start as u32 + count as u32 - 1,
                    super::modbus::MAX_READ_REGISTERS
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../../../../scripts/daq/rig-map.toml");

    #[test]
    fn the_shipped_example_parses() {
        let m = RegisterMap::parse("rig-map.toml", EXAMPLE).unwrap();
        assert_eq!(m.slave_id, 1);
        assert_eq!(m.valve.volts_of(m.valve.null_bits()), 0.0);
        // Round trips within one count.
        for v in [-1.8, -0.4, 0.0, 0.25, 1.8] {
            let back = m.valve.volts_of(m.valve.raw_of(v));
            assert!(
                (back - v).abs() <= m.valve.volt_per_count / 2.0 + 1e-15,
                "{v} -> {back}"
            );
        }
        for s in m.sensors() {
            for x in [s.min, 0.5 * (s.min + s.max), s.max] {
                let back = s.si_of(s.raw_of(x));
                assert!(
                    (back - x).abs() <= s.scale.abs() / 2.0 + 1e-12,
                    "{x} -> {back}"
                );
            }
        }
    }

    fn err(src: &str) -> MapError {
        RegisterMap::parse("m.toml", src).unwrap_err()
    }

    #[test]
    fn errors_name_the_line_and_field() {
        // A value out of range: the field and its line.
        let bad = EXAMPLE.replace("slave_id = 1", "slave_id = 0");
        let e = err(&bad);
        assert_eq!(e.field, "slave_id");
        let line = bad.lines().position(|l| l.starts_with("slave_id")).unwrap() + 1;
        assert_eq!(e.line, Some(line));
        assert!(e.to_string().contains("1..=247"), "{e}");

        // A sensor whose raw type cannot cover its range.
        let bad = EXAMPLE.replacen("scale = 5.0e-6", "scale = 1.0e-6", 1);
        let e = err(&bad);
        assert_eq!(e.field, "position.scale");
        assert!(
            bad.lines()
                .nth(e.line.unwrap() - 1)
                .unwrap()
                .contains("1.0e-6"),
            "{e}"
        );

        // Two sensors on one register.
        let bad = EXAMPLE.replace("register = 4", "register = 3");
        let e = err(&bad);
        assert_eq!(e.field, "p_o.register", "{e}");
        assert!(e.message.contains("p_i"), "{e}");

        // An unknown key, a wrong type, a missing table: serde's message with the line.
        let e = err(&EXAMPLE.replace("timeout_ms = 50", "timeout_msec = 50"));
        assert!(e.message.contains("timeout_msec"), "{e}");
        assert!(e.line.is_some(), "{e}");
        let e = err(&EXAMPLE.replace("type = \"u16\"", "type = \"u32\""));
        assert!(
            e.message.contains("i16") && e.message.contains("u16"),
            "{e}"
        );
        let cut = EXAMPLE.split("[p_o]").next().unwrap();
        let e = err(cut);
        assert!(e.message.contains("p_o"), "{e}");

        // The valve's range must fit its DAC.
        let e = err(&EXAMPLE.replace("limit_v = 1.8", "limit_v = 20.0"));
        assert_eq!(e.field, "valve.limit_v");
        assert!(e.to_string().starts_with("register map m.toml:"), "{e}");
    }
}
