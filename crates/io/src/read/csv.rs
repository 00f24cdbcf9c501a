//! The streaming CSV signal reader: a header row, a time column in seconds, one sample per
//! data row. Rows are read into one reused record, so memory stays flat.

use std::io::Read;
use std::path::PathBuf;

use super::{describe_nonfinite, NonFinitePolicy, ReaderConfig, Sample};
use crate::read::field::shorten;
use crate::{Error, Location, Result};

/// Time column names tried when none is configured, in order.
pub const DEFAULT_TIME_COLUMNS: [&str; 3] = ["t", "time", "time_s"];

/// Reads aligned samples of named columns from a CSV file with a header row.
pub struct CsvSignalReader<R: Read> {
    reader: csv::Reader<R>,
    path: PathBuf,
    record: csv::StringRecord,
    signals: Vec<String>,
    time_index: usize,
    time_name: String,
    columns: Vec<usize>,
    values: Vec<f64>,
    last_time_s: Option<f64>,
    line: u64,
    samples: u64,
    done: bool,
    non_finite: NonFinitePolicy,
}

impl<R: Read> CsvSignalReader<R> {
    /// Reads the header of `source` and finds the time column and the `signals` columns.
    /// Fields are trimmed; lines starting with `#` are comments.
    pub fn new(
        source: R,
        path: PathBuf,
        signals: Vec<String>,
        config: &ReaderConfig,
    ) -> Result<Self> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(source);
        let header = reader
            .headers()
            .map_err(|source| Error::Csv {
                path: path.clone(),
                line: 1,
                source,
            })?
            .clone();
        let names: Vec<&str> = header.iter().collect();
        let available = names.join(", ");
        let find = |want: &str| {
            names
                .iter()
                .position(|n| *n == want)
                .or_else(|| names.iter().position(|n| n.eq_ignore_ascii_case(want)))
        };
        let time_index = match &config.time_column {
            Some(name) => find(name).ok_or_else(|| Error::NoTimeColumn {
                path: path.clone(),
                tried: format!("`{name}`"),
                available: available.clone(),
            })?,
            None => DEFAULT_TIME_COLUMNS
                .iter()
                .find_map(|n| find(n))
                .ok_or_else(|| Error::NoTimeColumn {
                    path: path.clone(),
                    tried: DEFAULT_TIME_COLUMNS
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    available: available.clone(),
                })?,
        };
        let columns = signals
            .iter()
            .map(|s| {
                names
                    .iter()
                    .position(|n| n == s)
                    .ok_or_else(|| Error::MissingColumn {
                        path: path.clone(),
                        signal: s.clone(),
                        available: available.clone(),
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        let n = signals.len();
        Ok(Self {
            reader,
            path,
            record: csv::StringRecord::new(),
            signals,
            time_name: names[time_index].to_string(),
            time_index,
            columns,
            values: vec![f64::NAN; n],
            last_time_s: None,
            line: 1,
            samples: 0,
            done: false,
            non_finite: config.non_finite,
        })
    }

    /// The requested column names.
    pub fn signals(&self) -> &[String] {
        &self.signals
    }

    /// How many samples were yielded so far.
    pub fn samples_read(&self) -> u64 {
        self.samples
    }

    /// The line of the last yielded sample.
    pub fn location(&self) -> Option<Location> {
        (self.samples > 0).then_some(Location::Csv { line: self.line })
    }

    fn parse(&self, column: usize, name: &str) -> Result<f64> {
        let text = self.record.get(column).unwrap_or("");
        text.parse::<f64>().map_err(|_| Error::NonNumeric {
            path: self.path.clone(),
            at: Location::Csv { line: self.line },
            signal: name.to_string(),
            value: if text.is_empty() {
                "an empty field".to_string()
            } else {
                format!("`{}`", shorten(text))
            },
        })
    }

    /// The next row as a sample; `Ok(None)` at the end or after an error.
    pub fn next_sample(&mut self) -> Result<Option<Sample<'_>>> {
        if self.done {
            return Ok(None);
        }
        let result = self.read_row();
        match result {
            Ok(true) => Ok(Some(Sample {
                time_s: self.last_time_s.unwrap_or(f64::NAN),
                values: &self.values,
            })),
            Ok(false) => {
                self.done = true;
                Ok(None)
            }
            Err(e) => {
                self.done = true;
                Err(e)
            }
        }
    }

    fn read_row(&mut self) -> Result<bool> {
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|source| Error::Csv {
                path: self.path.clone(),
                line: source.position().map(|p| p.line()).unwrap_or(self.line + 1),
                source,
            })?;
        if !more {
            return Ok(false);
        }
        self.line = self
            .record
            .position()
            .map(|p| p.line())
            .unwrap_or(self.line + 1);
        let at = Location::Csv { line: self.line };
        let t = self.parse(self.time_index, &self.time_name)?;
        if !t.is_finite() {
            return Err(Error::NonFinite {
                path: self.path.clone(),
                at,
                signal: self.time_name.clone(),
                value: describe_nonfinite(t),
            });
        }
        if let Some(prev) = self.last_time_s {
            if t <= prev {
                return Err(Error::TimeBackwards {
                    path: self.path.clone(),
                    at,
                    time_s: t,
                    previous_s: prev,
                });
            }
        }
        for k in 0..self.columns.len() {
            let v = self.parse(self.columns[k], &self.signals[k])?;
            if !v.is_finite() && self.non_finite == NonFinitePolicy::Error {
                return Err(Error::NonFinite {
                    path: self.path.clone(),
                    at,
                    signal: self.signals[k].clone(),
                    value: describe_nonfinite(v),
                });
            }
            self.values[k] = v;
        }
        self.last_time_s = Some(t);
        self.samples += 1;
        Ok(true)
    }
}
