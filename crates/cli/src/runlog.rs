//! The run's MCAP log: a [`Recorder`] writing the topics of design.md as JSON messages.
//!
//! Topics (all `message_encoding = "json"`, `schema_encoding = "jsonschema"`,
//! `log_time` = scenario time in ns): `/loop/<signal>` `{"setpoint","measured","error"}`,
//! `/actuator` `{"u": [...]}`, `/plant` `{<signal>: value, ...}`, `/estimator/<name>`
//! `{"theta": [...], "labels": [...]}`, `/timing` `{"controller_ns": u64}`.
//!
//! Per-message cost is kept small: each message is formatted by hand into one reused
//! `String` (no `serde_json::Value` per message). Constants go in the schemas (the input
//! names and unit of `/actuator`, the units of `/plant`, the labels of each estimator,
//! also as a JSON-schema `const`) and the estimator labels are written in the *first*
//! `/estimator/<name>` message only. Only `/timing` carries wall-clock measurements, so
//! two runs with the same seed produce identical messages on every other topic.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;
use hydrac_io::record::{ChannelId, McapRecorder as IoRecorder, RecordCompression, RecorderConfig};

use crate::runner::{Layout, Recorder, Sample};

/// Writes a run to an MCAP file through the io crate's recorder (which closes and flushes
/// a chunk every second of log time, so even a killed run leaves a readable prefix).
pub struct McapRecorder {
    writer: Option<IoRecorder>,
    buf: String,
    ch_loops: Vec<ChannelId>,
    ch_actuator: Option<ChannelId>,
    ch_plant: Option<ChannelId>,
    ch_estimators: Vec<ChannelId>,
    ch_timing: Option<ChannelId>,
    layout: Option<Layout>,
    labels_json: Vec<String>,
    plant_keys: Vec<String>,
}

fn json_str(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Appends a finite number, or `null`, in the shortest round-trip form with a decimal
/// point or exponent (`-60.0`, `1e-7`), so readers see floats. `ryu` (what serde_json
/// uses) is about twice as fast as `std`'s formatting, which dominated logging under perf.
fn json_num(out: &mut String, v: f64) {
    if v.is_finite() {
        let mut b = ryu::Buffer::new();
        out.push_str(b.format_finite(v));
    } else {
        out.push_str("null");
    }
}

fn unit_of(signal: &str) -> &'static str {
    if signal.starts_with("theta") {
        "deg"
    } else if signal.starts_with('p') {
        "Pa"
    } else if signal.starts_with('f') {
        "N"
    } else if signal.starts_with('x') || signal.starts_with('y') {
        "m"
    } else {
        ""
    }
}

impl McapRecorder {
    /// Creates the file (truncating it).
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        // LZ4 rather than the default zstd: zstd took a quarter of a 1 kHz MIMO run's
        // time under `perf`; LZ4 is read by Foxglove and the Python `mcap` package alike.
        let config = RecorderConfig {
            compression: RecordCompression::Lz4,
            ..RecorderConfig::default()
        };
        let writer = IoRecorder::create(path, &config)
            .with_context(|| format!("cannot start the MCAP log {}", path.display()))?;
        Ok(McapRecorder {
            writer: Some(writer),
            buf: String::with_capacity(4096),
            ch_loops: Vec::new(),
            ch_actuator: None,
            ch_plant: None,
            ch_estimators: Vec::new(),
            ch_timing: None,
            layout: None,
            labels_json: Vec::new(),
            plant_keys: Vec::new(),
        })
    }

    fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
    ) -> anyhow::Result<ChannelId> {
        let schema: serde_json::Value = serde_json::from_str(schema)
            .with_context(|| format!("internal: bad JSON schema for {topic}"))?;
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| anyhow::anyhow!("the MCAP log is already finished"))?;
        Ok(w.add_channel(topic, schema_name, &schema)?)
    }

    fn put(&mut self, channel: Option<ChannelId>, t_ns: u64) -> anyhow::Result<()> {
        let (Some(w), Some(c)) = (self.writer.as_mut(), channel) else {
            anyhow::bail!("the MCAP log is not started or already finished");
        };
        w.write_bytes(c, t_ns, self.buf.as_bytes())?;
        Ok(())
    }
}

impl Recorder for McapRecorder {
    fn start(&mut self, layout: &Layout) -> anyhow::Result<()> {
        let num = r#"{"type":"number"}"#;
        for s in &layout.loop_signals {
            let schema = format!(
                r#"{{"type":"object","title":"loop {s}","description":"set-point, measurement and error (set-point minus measurement) of the controlled signal {s}, in {}","properties":{{"setpoint":{num},"measured":{num},"error":{num}}},"required":["setpoint","measured","error"]}}"#,
                match unit_of(s) {
                    "" => "the plant's unit",
                    u => u,
                }
            );
            let c = self.channel(&format!("/loop/{s}"), "hydrac.Loop", &schema)?;
            self.ch_loops.push(c);
        }
        let mut names = String::new();
        for (i, n) in layout.input_names.iter().enumerate() {
            if i > 0 {
                names.push(',');
            }
            json_str(&mut names, n);
        }
        let schema = format!(
            r#"{{"type":"object","title":"actuator","description":"valve commands applied, saturated, in {unit}; element i drives the input named in x-inputs[i]","x-inputs":[{names}],"x-unit":"{unit}","properties":{{"u":{{"type":"array","items":{num},"minItems":{n},"maxItems":{n}}}}},"required":["u"]}}"#,
            unit = layout.input_unit,
            n = layout.input_names.len()
        );
        self.ch_actuator = Some(self.channel("/actuator", "hydrac.Actuator", &schema)?);
        let mut props = String::new();
        self.plant_keys.clear();
        for (i, &si) in layout.record_signals.iter().enumerate() {
            let name = layout.signal_names[si];
            if i > 0 {
                props.push(',');
            }
            json_str(&mut props, name);
            let _ = write!(
                props,
                r#":{{"type":"number","x-unit":"{}"}}"#,
                unit_of(name)
            );
            let mut key = String::new();
            json_str(&mut key, name);
            key.push(':');
            self.plant_keys.push(key);
        }
        let schema = format!(
            r#"{{"type":"object","title":"plant {}","description":"measured plant signals: angles in degrees, positions in metres, forces in newtons, pressures in pascals","properties":{{{props}}}}}"#,
            layout.plant_name
        );
        self.ch_plant = Some(self.channel("/plant", "hydrac.Plant", &schema)?);
        for e in &layout.estimators {
            let mut labels = String::from("[");
            for (i, l) in e.labels.iter().enumerate() {
                if i > 0 {
                    labels.push(',');
                }
                json_str(&mut labels, l);
            }
            labels.push(']');
            let schema = format!(
                r#"{{"type":"object","title":"estimator {name}","description":"on-line model estimates; theta[i] is the parameter labels[i]; labels are written in the first message only and fixed by this schema","properties":{{"theta":{{"type":"array","items":{num}}},"labels":{{"type":"array","items":{{"type":"string"}},"const":{labels}}}}},"required":["theta"]}}"#,
                name = e.name
            );
            let c = self.channel(
                &format!("/estimator/{}", e.name),
                "hydrac.Estimator",
                &schema,
            )?;
            self.ch_estimators.push(c);
            self.labels_json.push(labels);
        }
        let schema = r#"{"type":"object","title":"timing","description":"wall-clock compute time of the control steps of this sample, ns (the only non-deterministic topic)","properties":{"controller_ns":{"type":"integer","minimum":0}},"required":["controller_ns"]}"#;
        self.ch_timing = Some(self.channel("/timing", "hydrac.Timing", schema)?);
        self.layout = Some(layout.clone());
        Ok(())
    }

    fn record(&mut self, s: &Sample<'_>) -> anyhow::Result<()> {
        let layout = self
            .layout
            .take()
            .ok_or_else(|| anyhow::anyhow!("record before start"))?;
        let r = (|| -> anyhow::Result<()> {
            for (i, row) in s.loops.iter().enumerate() {
                self.buf.clear();
                self.buf.push_str("{\"setpoint\":");
                json_num(&mut self.buf, row[0]);
                self.buf.push_str(",\"measured\":");
                json_num(&mut self.buf, row[1]);
                self.buf.push_str(",\"error\":");
                json_num(&mut self.buf, row[2]);
                self.buf.push('}');
                self.put(Some(self.ch_loops[i]), s.t_ns)?;
            }
            self.buf.clear();
            self.buf.push_str("{\"u\":[");
            for (i, &v) in s.u.iter().enumerate() {
                if i > 0 {
                    self.buf.push(',');
                }
                json_num(&mut self.buf, v);
            }
            self.buf.push_str("]}");
            self.put(self.ch_actuator, s.t_ns)?;
            self.buf.clear();
            self.buf.push('{');
            for (i, &si) in layout.record_signals.iter().enumerate() {
                if i > 0 {
                    self.buf.push(',');
                }
                self.buf.push_str(&self.plant_keys[i]);
                json_num(&mut self.buf, s.plant[si]);
            }
            self.buf.push('}');
            self.put(self.ch_plant, s.t_ns)?;
            for (ei, e) in layout.estimators.iter().enumerate() {
                self.buf.clear();
                self.buf.push_str("{\"theta\":[");
                for (i, &v) in s.theta[e.offset..e.offset + e.labels.len()]
                    .iter()
                    .enumerate()
                {
                    if i > 0 {
                        self.buf.push(',');
                    }
                    json_num(&mut self.buf, v);
                }
                self.buf.push(']');
                if s.k == 0 {
                    self.buf.push_str(",\"labels\":");
                    self.buf.push_str(&self.labels_json[ei]);
                }
                self.buf.push('}');
                self.put(Some(self.ch_estimators[ei]), s.t_ns)?;
            }
            self.buf.clear();
            let _ = write!(self.buf, "{{\"controller_ns\":{}}}", s.controller_ns);
            self.put(self.ch_timing, s.t_ns)?;
            Ok(())
        })();
        self.layout = Some(layout);
        r
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        if let Some(w) = self.writer.take() {
            w.finish().context("cannot finish the MCAP log")?;
        }
        Ok(())
    }
}

/// One message read back from an MCAP log.
#[derive(Debug, Clone)]
pub struct LogMessage {
    /// Topic.
    pub topic: String,
    /// log_time, ns.
    pub log_time_ns: u64,
    /// The JSON payload.
    pub data: serde_json::Value,
}

/// Reads every JSON message of an MCAP file (any source), in file order.
pub fn read_json_messages(path: &Path) -> anyhow::Result<Vec<LogMessage>> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes)
        .with_context(|| format!("{} is not an MCAP file", path.display()))?
    {
        let m = m.with_context(|| format!("{}: damaged MCAP record", path.display()))?;
        if m.channel.message_encoding != "json" {
            continue;
        }
        let data: serde_json::Value = serde_json::from_slice(&m.data).with_context(|| {
            format!(
                "{}: message on {} at {} ns is not JSON",
                path.display(),
                m.channel.topic,
                m.log_time
            )
        })?;
        out.push(LogMessage {
            topic: m.channel.topic.clone(),
            log_time_ns: m.log_time,
            data,
        });
    }
    Ok(out)
}
