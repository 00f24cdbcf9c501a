//! The error type of `hydrac-io` and [`Location`], the place in a log an error points at.

use std::fmt;
use std::path::PathBuf;

/// The result type of `hydrac-io`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Where in a log something happened: an MCAP message or a CSV line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// An MCAP message, by its topic, sequence number and log time.
    Mcap {
        /// The message's topic.
        topic: String,
        /// The message's sequence number as the writer stored it.
        sequence: u32,
        /// The message's log time in nanoseconds.
        log_time_ns: u64,
    },
    /// A line of a CSV file (1-based, counting the header as line 1).
    Csv {
        /// The 1-based line number.
        line: u64,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Mcap {
                topic,
                sequence,
                log_time_ns,
            } => write!(
                f,
                "topic {topic}, sequence {sequence}, log time {:.9} s ({log_time_ns} ns)",
                *log_time_ns as f64 * 1e-9
            ),
            Location::Csv { line } => write!(f, "line {line}"),
        }
    }
}

/// Renders an optional location of the last good sample.
fn describe_last_good(at: &Option<Location>) -> String {
    match at {
        Some(at) => format!("the last good sample was at {at}"),
        None => "no sample was read before it".to_string(),
    }
}

/// Everything that can go wrong while reading or recording a log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened or created.
    #[error("cannot open {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Reading or writing a file failed after it was opened.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is neither MCAP nor CSV.
    #[error(
        "{path}: unknown log format: expected an MCAP file (it starts with the MCAP magic \
         bytes) or a CSV file (name ending in .csv)"
    )]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// A signal name could not be parsed.
    #[error("bad signal name `{signal}`: {reason}")]
    BadSignalName {
        /// The name as given.
        signal: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// No signals were requested.
    #[error("no signals requested: name at least one signal to read")]
    NoSignals,
    /// The topic of a requested signal is not in the log.
    #[error("{path}: signal `{signal}` needs topic `{topic}`, which is not in the log; topics in the log: {available}")]
    MissingTopic {
        /// The file.
        path: PathBuf,
        /// The requested signal.
        signal: String,
        /// The topic it names.
        topic: String,
        /// The topics that exist, comma separated.
        available: String,
    },
    /// A message of the signal's topic has no such field.
    #[error("{path}: at {at}: signal `{signal}`: the message has no field `{field}`; fields there: {available}")]
    MissingField {
        /// The file.
        path: PathBuf,
        /// The message.
        at: Location,
        /// The requested signal.
        signal: String,
        /// The field path that is missing (the part of the signal after the topic).
        field: String,
        /// The fields that exist in that message, comma separated.
        available: String,
    },
    /// A CSV file has no column of that name.
    #[error("{path}: no column `{signal}`; columns in the header: {available}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The requested column.
        signal: String,
        /// The header's columns, comma separated.
        available: String,
    },
    /// A CSV file has no time column.
    #[error("{path}: no time column: looked for {tried}; columns in the header: {available} (name the time column explicitly)")]
    NoTimeColumn {
        /// The file.
        path: PathBuf,
        /// The names tried.
        tried: String,
        /// The header's columns, comma separated.
        available: String,
    },
    /// A value is not a number.
    #[error("{path}: at {at}: signal `{signal}` is not a number: {value}")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// Where.
        at: Location,
        /// The signal (or `time`).
        signal: String,
        /// The offending value as text (shortened).
        value: String,
    },
    /// A value is NaN or infinite (or JSON `null`, which is how JSON writers store them).
    #[error("{path}: at {at}: signal `{signal}` is not finite ({value}); samples must be finite numbers (skip such samples with --skip-bad)")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Where.
        at: Location,
        /// The signal.
        signal: String,
        /// The value as text: `NaN`, `inf`, `-inf` or `null`.
        value: String,
    },
    /// A timestamp is not later than the one before it.
    #[error("{path}: at {at}: time goes backwards or stands still: {time_s} s after {previous_s} s; sample times must increase strictly")]
    TimeBackwards {
        /// The file.
        path: PathBuf,
        /// Where.
        at: Location,
        /// This timestamp in seconds.
        time_s: f64,
        /// The previous timestamp in seconds.
        previous_s: f64,
    },
    /// A message is older than a sample already produced, so the log is not in log-time order.
    #[error("{path}: at {at}: message is older than the sample already produced at {sample_s} s; the reader needs the log in log-time order")]
    OutOfOrder {
        /// The file.
        path: PathBuf,
        /// The late message.
        at: Location,
        /// The time of the sample already produced, in seconds.
        sample_s: f64,
    },
    /// A signal has no value at or before the first sample.
    #[error("{path}: signal `{signal}` has no message at or before the first sample ({at}); every signal needs a value by the first sample of `{clock}`")]
    NoValueBeforeFirstSample {
        /// The file.
        path: PathBuf,
        /// The signal without a value.
        signal: String,
        /// The first sample.
        at: Location,
        /// The signal whose topic sets the sample times.
        clock: String,
    },
    /// A message is not JSON, or its JSON does not parse.
    #[error("{path}: at {at}: {reason}")]
    BadMessage {
        /// The file.
        path: PathBuf,
        /// The message.
        at: Location,
        /// What is wrong.
        reason: String,
    },
    /// The MCAP file ends in the middle of a record: everything before was read.
    #[error("{path} is truncated: it ends inside a record after {bytes_read} bytes; {}; {samples} samples were read before the damage", describe_last_good(.last_good))]
    McapTruncated {
        /// The file.
        path: PathBuf,
        /// Bytes read from the file when the end was hit.
        bytes_read: u64,
        /// The last sample yielded before the damage.
        last_good: Option<Location>,
        /// How many samples were yielded before the damage.
        samples: u64,
    },
    /// The MCAP file is damaged (bad CRC, bad record, bad compression stream).
    #[error("{path} is corrupt near byte {bytes_read}: {source}; {}; {samples} samples were read before the damage", describe_last_good(.last_good))]
    McapCorrupt {
        /// The file.
        path: PathBuf,
        /// Bytes read from the file when the damage was found.
        bytes_read: u64,
        /// The last sample yielded before the damage.
        last_good: Option<Location>,
        /// How many samples were yielded before the damage.
        samples: u64,
        /// What the MCAP parser found.
        source: mcap::McapError,
    },
    /// A CSV record could not be read (bad UTF-8, wrong number of fields).
    #[error("{path}: line {line}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: u64,
        /// The CSV parser's reason.
        source: csv::Error,
    },
    /// The MCAP writer failed.
    #[error("writing MCAP {path}: {source}")]
    Record {
        /// The file.
        path: PathBuf,
        /// The writer's reason.
        source: mcap::McapError,
    },
    /// A message was written to a channel id the recorder did not hand out.
    #[error("{path}: unknown recorder channel {channel}")]
    UnknownChannel {
        /// The file.
        path: PathBuf,
        /// The channel id.
        channel: u16,
    },
    /// A message could not be serialized to JSON.
    #[error("{path}: cannot serialize a message for topic {topic}: {reason}")]
    Serialize {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The serializer's reason.
        reason: String,
    },
}

impl Error {
    /// True for [`Error::McapTruncated`]: the log ended early, every sample before the
    /// damage was already yielded, and a caller may choose to use them.
    pub fn is_truncation(&self) -> bool {
        matches!(self, Error::McapTruncated { .. })
    }
}
