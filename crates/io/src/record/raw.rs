//! [`RawWriter`]: an MCAP writer for uncompressed chunks, written record by record from the
//! MCAP specification (<https://mcap.dev/spec>) so that a message costs one header and one
//! copy into the open chunk's buffer. The mcap crate's writer passes every record field
//! through a stack of `Write` adapters (chunk CRC, compressor, data-section CRC, sink), and
//! for small JSON messages those calls cost more than the JSON itself.
//!
//! The file has the layout the mcap crate writes: magic, Header, the Schema and Channel
//! records, then per chunk a Chunk record (compression `""`) followed by one MessageIndex
//! record per channel with messages in it; DataEnd with the data-section CRC; a summary
//! section repeating the schemas and channels, with Statistics and one ChunkIndex per
//! chunk, and a SummaryOffset per group; the Footer with the summary CRC; magic. Every
//! chunk carries the CRC-32 of its records. Allocation-free per message once the chunk
//! buffer and the per-channel index lists have grown to a chunk's worth.

use std::fs::File;
use std::io::{BufWriter, Write};

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_MESSAGE_INDEX: u8 = 0x07;
const OP_CHUNK_INDEX: u8 = 0x08;
const OP_STATISTICS: u8 = 0x0B;
const OP_SUMMARY_OFFSET: u8 = 0x0E;
const OP_DATA_END: u8 = 0x0F;

/// Message record header: channel id, sequence, log time, publish time.
const MESSAGE_HEADER_LEN: usize = 2 + 4 + 8 + 8;

fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_str(b: &mut Vec<u8>, s: &str) {
    put_u32(b, s.len() as u32);
    b.extend_from_slice(s.as_bytes());
}
/// A record: opcode, u64 body length, body.
fn put_record(b: &mut Vec<u8>, op: u8, body: &[u8]) {
    b.push(op);
    put_u64(b, body.len() as u64);
    b.extend_from_slice(body);
}

struct Schema {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

struct Channel {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
    /// Messages written on this channel.
    count: u64,
    /// (log time, offset in the open chunk's records) of each message in the open chunk.
    index: Vec<(u64, u64)>,
}

struct ChunkIndex {
    start_ns: u64,
    end_ns: u64,
    offset: u64,
    length: u64,
    /// (channel id, file offset of its MessageIndex record).
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    records_len: u64,
}

/// Writes an MCAP file with uncompressed chunks. See the module docs.
pub(crate) struct RawWriter {
    out: BufWriter<File>,
    /// Bytes written to `out` so far.
    pos: u64,
    data_crc: crc32fast::Hasher,
    schemas: Vec<Schema>,
    channels: Vec<Channel>,
    /// Records of the open chunk.
    chunk: Vec<u8>,
    /// Log-time bounds of the open chunk's messages.
    chunk_bounds: Option<(u64, u64)>,
    chunk_size_bytes: u64,
    chunk_indexes: Vec<ChunkIndex>,
    bounds: Option<(u64, u64)>,
    /// Scratch for records outside chunks.
    scratch: Vec<u8>,
}

impl RawWriter {
    /// Starts the file: magic and Header.
    pub(crate) fn new(
        out: BufWriter<File>,
        library: &str,
        chunk_size_bytes: u64,
    ) -> std::io::Result<RawWriter> {
        let mut w = RawWriter {
            out,
            pos: 0,
            data_crc: crc32fast::Hasher::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk: Vec::with_capacity(chunk_size_bytes.min(1 << 24) as usize + (1 << 16)),
            chunk_bounds: None,
            chunk_size_bytes,
            chunk_indexes: Vec::new(),
            bounds: None,
            scratch: Vec::new(),
        };
        let mut body = Vec::new();
        put_str(&mut body, "");
        put_str(&mut body, library);
        let mut b = MAGIC.to_vec();
        put_record(&mut b, OP_HEADER, &body);
        w.emit(&b)?;
        Ok(w)
    }

    /// Writes `bytes` to the data section.
    fn emit(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.pos += bytes.len() as u64;
        Ok(())
    }

    fn schema_body(s: &Schema, b: &mut Vec<u8>) {
        put_u16(b, s.id);
        put_str(b, &s.name);
        put_str(b, &s.encoding);
        put_u32(b, s.data.len() as u32);
        b.extend_from_slice(&s.data);
    }

    fn channel_body(c: &Channel, b: &mut Vec<u8>) {
        put_u16(b, c.id);
        put_u16(b, c.schema_id);
        put_str(b, &c.topic);
        put_str(b, &c.message_encoding);
        put_u32(b, 0); // metadata: an empty map
    }

    /// Adds a schema and a channel using it (each its own record, outside chunks, after
    /// closing any open chunk); returns the channel id.
    pub(crate) fn add_channel(
        &mut self,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        topic: &str,
        message_encoding: &str,
    ) -> std::io::Result<u16> {
        self.finish_chunk()?;
        let s = Schema {
            id: self.schemas.len() as u16 + 1,
            name: schema_name.to_string(),
            encoding: schema_encoding.to_string(),
            data: schema.to_vec(),
        };
        let c = Channel {
            id: self.channels.len() as u16,
            schema_id: s.id,
            topic: topic.to_string(),
            message_encoding: message_encoding.to_string(),
            count: 0,
            index: Vec::new(),
        };
        let mut body = Vec::new();
        let mut b = Vec::new();
        Self::schema_body(&s, &mut body);
        put_record(&mut b, OP_SCHEMA, &body);
        body.clear();
        Self::channel_body(&c, &mut body);
        put_record(&mut b, OP_CHANNEL, &body);
        self.emit(&b)?;
        let id = c.id;
        self.schemas.push(s);
        self.channels.push(c);
        Ok(id)
    }

    /// Appends a message to the open chunk (closing the chunk first when it has grown past
    /// the target size). `channel` must come from [`RawWriter::add_channel`].
    pub(crate) fn write(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time_ns: u64,
        data: &[u8],
    ) -> std::io::Result<()> {
        if self.chunk.len() as u64 > self.chunk_size_bytes {
            self.finish_chunk()?;
        }
        let c = &mut self.channels[channel as usize];
        c.count += 1;
        c.index.push((log_time_ns, self.chunk.len() as u64));
        let b = &mut self.chunk;
        b.push(OP_MESSAGE);
        put_u64(b, (MESSAGE_HEADER_LEN + data.len()) as u64);
        put_u16(b, channel);
        put_u32(b, sequence);
        put_u64(b, log_time_ns);
        put_u64(b, log_time_ns);
        b.extend_from_slice(data);
        let widen = |o: Option<(u64, u64)>| match o {
            None => (log_time_ns, log_time_ns),
            Some((s, e)) => (s.min(log_time_ns), e.max(log_time_ns)),
        };
        self.chunk_bounds = Some(widen(self.chunk_bounds));
        self.bounds = Some(widen(self.bounds));
        Ok(())
    }

    /// Writes the open chunk, if it has messages, and its message indexes.
    pub(crate) fn finish_chunk(&mut self) -> std::io::Result<()> {
        let Some((start_ns, end_ns)) = self.chunk_bounds.take() else {
            return Ok(());
        };
        let records_len = self.chunk.len() as u64;
        let mut head = Vec::with_capacity(64);
        head.push(OP_CHUNK);
        put_u64(&mut head, 8 + 8 + 8 + 4 + 4 + 8 + records_len);
        put_u64(&mut head, start_ns);
        put_u64(&mut head, end_ns);
        put_u64(&mut head, records_len);
        put_u32(&mut head, crc32fast::hash(&self.chunk));
        put_str(&mut head, "");
        put_u64(&mut head, records_len);
        let offset = self.pos;
        self.emit(&head)?;
        let chunk = std::mem::take(&mut self.chunk);
        let r = self.emit(&chunk);
        self.chunk = chunk;
        self.chunk.clear();
        r?;
        let length = self.pos - offset;
        let index_start = self.pos;
        let mut offsets = Vec::new();
        let mut b = std::mem::take(&mut self.scratch);
        b.clear();
        for c in &mut self.channels {
            if c.index.is_empty() {
                continue;
            }
            offsets.push((c.id, index_start + b.len() as u64));
            b.push(OP_MESSAGE_INDEX);
            put_u64(&mut b, 2 + 4 + 16 * c.index.len() as u64);
            put_u16(&mut b, c.id);
            put_u32(&mut b, 16 * c.index.len() as u32);
            for &(t, o) in &c.index {
                put_u64(&mut b, t);
                put_u64(&mut b, o);
            }
            c.index.clear();
        }
        let r = self.emit(&b);
        let message_index_length = b.len() as u64;
        self.scratch = b;
        r?;
        self.chunk_indexes.push(ChunkIndex {
            start_ns,
            end_ns,
            offset,
            length,
            message_index_offsets: offsets,
            message_index_length,
            records_len,
        });
        Ok(())
    }

    /// Closes the open chunk and flushes the file buffer.
    pub(crate) fn flush(&mut self) -> std::io::Result<()> {
        self.finish_chunk()?;
        self.out.flush()
    }

    /// Writes DataEnd, the summary section and the footer, and flushes.
    pub(crate) fn finish(&mut self) -> std::io::Result<()> {
        self.finish_chunk()?;
        let mut b = Vec::new();
        put_record(
            &mut b,
            OP_DATA_END,
            &self.data_crc.clone().finalize().to_le_bytes(),
        );
        self.emit(&b)?;
        let summary_start = self.pos;
        let mut s = Vec::new();
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut body = Vec::new();
        let mut group = |s: &[u8], op: u8, start: usize| {
            if s.len() > start {
                groups.push((op, summary_start + start as u64, (s.len() - start) as u64));
            }
        };
        let g = s.len();
        for sc in &self.schemas {
            body.clear();
            Self::schema_body(sc, &mut body);
            put_record(&mut s, OP_SCHEMA, &body);
        }
        group(&s, OP_SCHEMA, g);
        let g = s.len();
        for c in &self.channels {
            body.clear();
            Self::channel_body(c, &mut body);
            put_record(&mut s, OP_CHANNEL, &body);
        }
        group(&s, OP_CHANNEL, g);
        let g = s.len();
        body.clear();
        let (start_ns, end_ns) = self.bounds.unwrap_or((0, 0));
        put_u64(&mut body, self.channels.iter().map(|c| c.count).sum());
        put_u16(&mut body, self.schemas.len() as u16);
        put_u32(&mut body, self.channels.len() as u32);
        put_u32(&mut body, 0); // attachments
        put_u32(&mut body, 0); // metadata
        put_u32(&mut body, self.chunk_indexes.len() as u32);
        put_u64(&mut body, start_ns);
        put_u64(&mut body, end_ns);
        let counted: Vec<&Channel> = self.channels.iter().filter(|c| c.count > 0).collect();
        put_u32(&mut body, 10 * counted.len() as u32);
        for c in counted {
            put_u16(&mut body, c.id);
            put_u64(&mut body, c.count);
        }
        put_record(&mut s, OP_STATISTICS, &body);
        group(&s, OP_STATISTICS, g);
        let g = s.len();
        for ci in &self.chunk_indexes {
            body.clear();
            put_u64(&mut body, ci.start_ns);
            put_u64(&mut body, ci.end_ns);
            put_u64(&mut body, ci.offset);
            put_u64(&mut body, ci.length);
            put_u32(&mut body, 10 * ci.message_index_offsets.len() as u32);
            for &(id, off) in &ci.message_index_offsets {
                put_u16(&mut body, id);
                put_u64(&mut body, off);
            }
            put_u64(&mut body, ci.message_index_length);
            put_str(&mut body, "");
            put_u64(&mut body, ci.records_len);
            put_u64(&mut body, ci.records_len);
            put_record(&mut s, OP_CHUNK_INDEX, &body);
        }
        group(&s, OP_CHUNK_INDEX, g);
        let summary_offset_start = summary_start + s.len() as u64;
        for (op, start, len) in groups {
            body.clear();
            body.push(op);
            put_u64(&mut body, start);
            put_u64(&mut body, len);
            put_record(&mut s, OP_SUMMARY_OFFSET, &body);
        }
        // The footer's CRC covers the summary section and the footer up to the CRC itself.
        s.push(OP_FOOTER);
        put_u64(&mut s, 8 + 8 + 4);
        put_u64(&mut s, summary_start);
        put_u64(&mut s, summary_offset_start);
        let crc = crc32fast::hash(&s);
        put_u32(&mut s, crc);
        s.extend_from_slice(MAGIC);
        self.out.write_all(&s)?;
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

    /// Writes 3 channels × `n` messages with chunks of about 1 KiB, `flush` every 50 steps.
    fn write_file(path: &std::path::Path, n: u64) -> Vec<(String, u64, Vec<u8>)> {
        let out = BufWriter::new(File::create(path).unwrap());
        let mut w = RawWriter::new(out, "test", 1024).unwrap();
        let topics = ["/a", "/b", "/c"];
        let mut ids = Vec::new();
        for t in topics {
            ids.push(w.add_channel("S", "jsonschema", b"{}", t, "json").unwrap());
        }
        let mut sent = Vec::new();
        for k in 0..n {
            for (i, t) in topics.iter().enumerate() {
                // /c only on even steps: a chunk may miss a channel.
                if i == 2 && k % 2 == 1 {
                    continue;
                }
                let data = format!("{{\"k\":{k},\"i\":{i}}}").into_bytes();
                w.write(ids[i], k as u32, k * 1000, &data).unwrap();
                sent.push((t.to_string(), k * 1000, data));
            }
            if k % 50 == 49 {
                w.flush().unwrap();
            }
        }
        w.finish().unwrap();
        sent
    }

    #[test]
    fn every_crc_validates_and_the_linear_reader_sees_every_message() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.mcap");
        let sent = write_file(&p, 400);
        let bytes = std::fs::read(&p).unwrap();
        let opts = LinearReaderOptions::default()
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_validate_chunk_crcs(true);
        let opts = LinearReaderOptions {
            check_finishes_after_end_magic: true,
            ..opts
        };
        let mut r = LinearReader::new_with_options(opts);
        let mut fed = 0;
        let mut messages = 0;
        let mut ops = Vec::new();
        while let Some(ev) = r.next_event() {
            match ev.unwrap() {
                LinearReadEvent::ReadRequest(n) => {
                    let n = n.min(bytes.len() - fed);
                    r.insert(n).copy_from_slice(&bytes[fed..fed + n]);
                    r.notify_read(n);
                    fed += n;
                }
                LinearReadEvent::Record { opcode, .. } => {
                    if opcode == OP_MESSAGE {
                        messages += 1;
                    }
                    ops.push(opcode);
                }
            }
        }
        assert_eq!(messages, sent.len());
        assert_eq!(fed, bytes.len());
        assert_eq!(ops.last(), Some(&OP_FOOTER));
        // And the message stream gives them back in order, with their channels.
        let got: Vec<(String, u64, Vec<u8>)> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.topic.clone(), m.log_time, m.data.to_vec())
            })
            .collect();
        assert!(got == sent);
    }

    #[test]
    fn the_summary_and_indexes_lead_to_every_message() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.mcap");
        let sent = write_file(&p, 400);
        let bytes = std::fs::read(&p).unwrap();
        let s = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let stats = s.stats.as_ref().expect("statistics");
        assert_eq!(stats.message_count, sent.len() as u64);
        assert_eq!(stats.channel_count, 3);
        assert_eq!(stats.schema_count, 3);
        assert_eq!(stats.message_start_time, 0);
        assert_eq!(stats.message_end_time, 399_000);
        assert_eq!(stats.channel_message_counts[&2], 200);
        assert_eq!(stats.chunk_count as usize, s.chunk_indexes.len());
        assert!(
            s.chunk_indexes.len() > 10,
            "{} chunks",
            s.chunk_indexes.len()
        );
        let mut via_chunks = Vec::new();
        let mut via_indexes = 0;
        for ci in &s.chunk_indexes {
            for m in s.stream_chunk(&bytes, ci).unwrap() {
                let m = m.unwrap();
                assert!(ci.message_start_time <= m.log_time && m.log_time <= ci.message_end_time);
                via_chunks.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
            }
            for (ch, entries) in s.read_message_indexes(&bytes, ci).unwrap() {
                for e in entries {
                    let m = s.seek_message(&bytes, ci, &e).unwrap();
                    assert_eq!(m.channel.topic, ch.topic);
                    assert_eq!(m.log_time, e.log_time);
                    via_indexes += 1;
                }
            }
        }
        assert!(via_chunks == sent);
        assert_eq!(via_indexes, sent.len());
    }
}
