//! The MCAP file itself: records, chunks, indexes and summary, written by the log.
//!
//! The `mcap` crate's writer compresses each chunk on the thread that writes, and the log's
//! writer thread is its slowest stage; it has no way to take chunks compressed elsewhere. So
//! the file is written here, record by record as the MCAP specification lays them out (the
//! record types' numbers from [`::mcap::records::op`]): the header, schemas and channels, the
//! attachment, chunks each followed by its message indexes, metadata, the data end with the
//! data section's CRC, then the summary (schemas, channels, statistics, chunk, attachment and
//! metadata indexes), its offsets and the footer. Chunks are compressed by a
//! [`ChunkPool`] and written in the order they were filled. The official readers check it
//! (`crates/sinks/tests/mcap_sink.rs`).

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};

use ::mcap::records::op;

use super::chunk_pool::{ChunkPool, CompressedChunk, SealedChunk};
use super::error::McapSinkError;
use super::LogCompression;

/// How the file is written.
#[derive(Debug, Clone)]
pub(crate) struct FileOptions {
    pub(crate) library: String,
    pub(crate) compression: LogCompression,
    pub(crate) compression_level: u32,
    pub(crate) compression_threads: u32,
    pub(crate) chunk_size_bytes: u64,
}

/// A byte sink that counts and CRCs what goes through it.
struct Counting<W: Write> {
    inner: BufWriter<W>,
    position: u64,
    crc: crc32fast::Hasher,
}

impl<W: Write> Counting<W> {
    fn write(&mut self, bytes: &[u8]) -> Result<(), McapSinkError> {
        self.inner.write_all(bytes)?;
        self.crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }
}

/// Little-endian fields of a record body.
#[derive(Default)]
struct Body(Vec<u8>);

impl Body {
    fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
    fn u16(&mut self, v: u16) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A string or byte array with a 4-byte length.
    fn bytes32(&mut self, v: &[u8]) -> &mut Self {
        self.u32(v.len() as u32);
        self.0.extend_from_slice(v);
        self
    }
    fn str(&mut self, v: &str) -> &mut Self {
        self.bytes32(v.as_bytes())
    }
    /// A map of strings: its length in bytes, then key and value of each entry in key order.
    fn str_map(&mut self, m: &BTreeMap<String, String>) -> &mut Self {
        let len: usize = m.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
        self.u32(len as u32);
        for (k, v) in m {
            self.str(k).str(v);
        }
        self
    }
}

struct SchemaRecord {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

struct ChannelRecord {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
}

struct ChunkIndex {
    start_ns: u64,
    end_ns: u64,
    offset: u64,
    length: u64,
    /// `(channel id, offset of its message index)`, by channel id.
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    compressed_size: u64,
    uncompressed_size: u64,
}

struct AttachmentIndex {
    offset: u64,
    length: u64,
    data_size: u64,
    name: String,
    media_type: String,
}

struct MetadataIndex {
    offset: u64,
    length: u64,
    name: String,
}

/// An MCAP file being written: channels are known by their slot, in the order they were added.
pub(crate) struct FileWriter<W: Write> {
    out: Counting<W>,
    options: FileOptions,
    compression_name: &'static str,
    schemas: Vec<SchemaRecord>,
    channels: Vec<ChannelRecord>,
    sequences: Vec<u32>,
    /// The chunk being filled.
    chunk: SealedChunk,
    pool: ChunkPool,
    /// Buffers back from written chunks, for the next ones.
    spare_records: Vec<Vec<u8>>,
    spare_compressed: Vec<Vec<u8>>,
    chunk_indexes: Vec<ChunkIndex>,
    attachment_indexes: Vec<AttachmentIndex>,
    metadata_indexes: Vec<MetadataIndex>,
    message_counts: Vec<u64>,
    message_bounds: Option<(u64, u64)>,
    /// A reused record body.
    body: Body,
}

impl<W: Write> FileWriter<W> {
    /// Writes the magic and the header, and starts the compression threads.
    pub(crate) fn create(writer: W, options: FileOptions) -> Result<Self, McapSinkError> {
        let pool = ChunkPool::new(
            options.compression,
            options.compression_level,
            options.compression_threads,
        )?;
        let compression_name = match options.compression {
            LogCompression::Zstd => "zstd",
            LogCompression::Lz4 => "lz4",
            LogCompression::None => "",
        };
        let mut w = Self {
            out: Counting {
                inner: BufWriter::with_capacity(1 << 20, writer),
                position: 0,
                crc: crc32fast::Hasher::new(),
            },
            options,
            compression_name,
            schemas: Vec::new(),
            channels: Vec::new(),
            sequences: Vec::new(),
            chunk: SealedChunk::default(),
            pool,
            spare_records: Vec::new(),
            spare_compressed: Vec::new(),
            chunk_indexes: Vec::new(),
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            message_counts: Vec::new(),
            message_bounds: None,
            body: Body::default(),
        };
        w.out.write(::mcap::MAGIC)?;
        let mut b = w.take_body();
        b.str("").str(&w.options.library.clone());
        w.record(op::HEADER, b)?;
        Ok(w)
    }

    fn take_body(&mut self) -> Body {
        let mut b = std::mem::take(&mut self.body);
        b.0.clear();
        b
    }

    /// Writes one record (opcode, length, body) to the file.
    fn record(&mut self, opcode: u8, body: Body) -> Result<(), McapSinkError> {
        let mut head = [0u8; 9];
        head[0] = opcode;
        head[1..].copy_from_slice(&(body.0.len() as u64).to_le_bytes());
        self.out.write(&head)?;
        self.out.write(&body.0)?;
        self.body = body;
        Ok(())
    }

    fn schema_body(b: &mut Body, s: &SchemaRecord) {
        b.u16(s.id).str(&s.name).str(&s.encoding).bytes32(&s.data);
    }

    fn channel_body(b: &mut Body, c: &ChannelRecord) {
        b.u16(c.id)
            .u16(c.schema_id)
            .str(&c.topic)
            .str(&c.message_encoding)
            .str_map(&BTreeMap::new());
    }

    /// Adds a channel (and its schema, unless an identical one is there) and writes both;
    /// its slot is the number of channels added before it.
    pub(crate) fn add_channel(
        &mut self,
        topic: &str,
        message_encoding: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: &[u8],
    ) -> Result<(), McapSinkError> {
        let known = self.schemas.iter().find(|s| {
            s.name == schema_name && s.encoding == schema_encoding && s.data == schema_data
        });
        let schema_id = match known {
            Some(s) => s.id,
            None => {
                let s = SchemaRecord {
                    id: self.schemas.len() as u16 + 1,
                    name: schema_name.into(),
                    encoding: schema_encoding.into(),
                    data: schema_data.into(),
                };
                let mut b = self.take_body();
                Self::schema_body(&mut b, &s);
                self.record(op::SCHEMA, b)?;
                let id = s.id;
                self.schemas.push(s);
                id
            }
        };
        let c = ChannelRecord {
            id: self.channels.len() as u16 + 1,
            schema_id,
            topic: topic.into(),
            message_encoding: message_encoding.into(),
        };
        let mut b = self.take_body();
        Self::channel_body(&mut b, &c);
        self.record(op::CHANNEL, b)?;
        self.channels.push(c);
        self.sequences.push(0);
        self.message_counts.push(0);
        self.chunk.index.push(Vec::new());
        Ok(())
    }

    /// Appends a message on the channel of `slot` to the open chunk, and hands the chunk to
    /// the compressors once it is full.
    pub(crate) fn message(
        &mut self,
        slot: usize,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), McapSinkError> {
        let Some(channel) = self.channels.get(slot) else {
            return Err(McapSinkError::Order("a message on a channel the log lacks"));
        };
        let records = &mut self.chunk.records;
        let offset = records.len() as u64;
        records.push(op::MESSAGE);
        records.extend_from_slice(&(2 + 4 + 8 + 8 + data.len() as u64).to_le_bytes());
        records.extend_from_slice(&channel.id.to_le_bytes());
        records.extend_from_slice(&self.sequences[slot].to_le_bytes());
        records.extend_from_slice(&log_time_ns.to_le_bytes());
        records.extend_from_slice(&log_time_ns.to_le_bytes());
        records.extend_from_slice(data);
        self.sequences[slot] = self.sequences[slot].wrapping_add(1);
        self.message_counts[slot] += 1;
        self.chunk.index[slot].push((log_time_ns, offset));
        if offset == 0 {
            self.chunk.start_ns = log_time_ns;
            self.chunk.end_ns = log_time_ns;
        } else {
            self.chunk.start_ns = self.chunk.start_ns.min(log_time_ns);
            self.chunk.end_ns = self.chunk.end_ns.max(log_time_ns);
        }
        self.message_bounds = Some(match self.message_bounds {
            None => (log_time_ns, log_time_ns),
            Some((lo, hi)) => (lo.min(log_time_ns), hi.max(log_time_ns)),
        });
        if self.chunk.records.len() as u64 >= self.options.chunk_size_bytes {
            self.seal_chunk()?;
        }
        Ok(())
    }

    /// Sends the open chunk to the compressors, writing the oldest ones first when enough
    /// are in flight.
    fn seal_chunk(&mut self) -> Result<(), McapSinkError> {
        if self.chunk.records.is_empty() {
            return Ok(());
        }
        while self.pool.in_flight() >= self.pool.capacity() {
            self.write_oldest_chunk()?;
        }
        let mut next = SealedChunk {
            records: self.spare_records.pop().unwrap_or_default(),
            index: Vec::with_capacity(self.channels.len()),
            start_ns: 0,
            end_ns: 0,
        };
        next.records.clear();
        next.index.resize_with(self.channels.len(), Vec::new);
        let sealed = std::mem::replace(&mut self.chunk, next);
        let out = self.spare_compressed.pop().unwrap_or_default();
        self.pool.send(sealed, out)
    }

    /// Seals the open chunk and writes every chunk in flight (before a record that closes
    /// the chunks: an attachment, metadata, the end of the data).
    fn flush_chunks(&mut self) -> Result<(), McapSinkError> {
        self.seal_chunk()?;
        while self.pool.in_flight() > 0 {
            self.write_oldest_chunk()?;
        }
        Ok(())
    }

    fn write_oldest_chunk(&mut self) -> Result<(), McapSinkError> {
        match self.pool.take() {
            Some(done) => self.write_chunk(done?),
            None => Ok(()),
        }
    }

    /// The chunk record, then one message index per channel in it.
    fn write_chunk(&mut self, c: CompressedChunk) -> Result<(), McapSinkError> {
        let CompressedChunk {
            mut sealed,
            compressed,
            crc,
        } = c;
        let offset = self.out.position;
        let mut b = self.take_body();
        b.u64(sealed.start_ns)
            .u64(sealed.end_ns)
            .u64(sealed.records.len() as u64)
            .u32(crc)
            .str(self.compression_name)
            .u64(compressed.len() as u64);
        let mut head = [0u8; 9];
        head[0] = op::CHUNK;
        head[1..].copy_from_slice(&((b.0.len() + compressed.len()) as u64).to_le_bytes());
        self.out.write(&head)?;
        self.out.write(&b.0)?;
        self.out.write(&compressed)?;
        self.body = b;
        let length = self.out.position - offset;
        let index_start = self.out.position;
        let mut message_index_offsets = Vec::new();
        for (slot, entries) in sealed.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let id = self.channels[slot].id;
            message_index_offsets.push((id, self.out.position));
            let mut b = self.take_body();
            b.u16(id).u32((entries.len() * 16) as u32);
            for &(t, o) in entries.iter() {
                b.u64(t).u64(o);
            }
            self.record(op::MESSAGE_INDEX, b)?;
            entries.clear();
        }
        self.chunk_indexes.push(ChunkIndex {
            start_ns: sealed.start_ns,
            end_ns: sealed.end_ns,
            offset,
            length,
            message_index_offsets,
            message_index_length: self.out.position - index_start,
            compressed_size: compressed.len() as u64,
            uncompressed_size: sealed.records.len() as u64,
        });
        self.spare_records.push(sealed.records);
        self.spare_compressed.push(compressed);
        Ok(())
    }

    /// An attachment record (its CRC over the fields before it).
    pub(crate) fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        data: &[u8],
    ) -> Result<(), McapSinkError> {
        self.flush_chunks()?;
        let offset = self.out.position;
        let mut b = self.take_body();
        // Zero times: the same run gives the same bytes.
        b.u64(0)
            .u64(0)
            .str(name)
            .str(media_type)
            .u64(data.len() as u64);
        b.0.extend_from_slice(data);
        let crc = crc32fast::hash(&b.0);
        b.u32(crc);
        self.record(op::ATTACHMENT, b)?;
        self.attachment_indexes.push(AttachmentIndex {
            offset,
            length: self.out.position - offset,
            data_size: data.len() as u64,
            name: name.into(),
            media_type: media_type.into(),
        });
        Ok(())
    }

    /// A metadata record.
    pub(crate) fn metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), McapSinkError> {
        self.flush_chunks()?;
        let offset = self.out.position;
        let mut b = self.take_body();
        b.str(name).str_map(metadata);
        self.record(op::METADATA, b)?;
        self.metadata_indexes.push(MetadataIndex {
            offset,
            length: self.out.position - offset,
            name: name.into(),
        });
        Ok(())
    }

    /// Writes the remaining chunks, the data end, the summary and the footer, and gives the
    /// writer back.
    pub(crate) fn finish(mut self) -> Result<W, McapSinkError> {
        self.flush_chunks()?;
        let data_crc = std::mem::take(&mut self.out.crc).finalize();
        let mut b = self.take_body();
        b.u32(data_crc);
        self.record(op::DATA_END, b)?;

        // The summary's CRC runs from its start through the footer's offsets.
        self.out.crc = crc32fast::Hasher::new();
        let summary_start = self.out.position;
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let schemas = std::mem::take(&mut self.schemas);
        let channels = std::mem::take(&mut self.channels);
        let chunk_indexes = std::mem::take(&mut self.chunk_indexes);
        let attachment_indexes = std::mem::take(&mut self.attachment_indexes);
        let metadata_indexes = std::mem::take(&mut self.metadata_indexes);

        let start = self.out.position;
        for s in &schemas {
            let mut b = self.take_body();
            Self::schema_body(&mut b, s);
            self.record(op::SCHEMA, b)?;
        }
        groups.push((op::SCHEMA, start, self.out.position - start));

        let start = self.out.position;
        for c in &channels {
            let mut b = self.take_body();
            Self::channel_body(&mut b, c);
            self.record(op::CHANNEL, b)?;
        }
        groups.push((op::CHANNEL, start, self.out.position - start));

        let start = self.out.position;
        let (lo, hi) = self.message_bounds.unwrap_or((0, 0));
        let counts: Vec<(u16, u64)> = channels
            .iter()
            .zip(&self.message_counts)
            .filter(|(_, &n)| n > 0)
            .map(|(c, &n)| (c.id, n))
            .collect();
        let mut b = self.take_body();
        b.u64(self.message_counts.iter().sum())
            .u16(schemas.len() as u16)
            .u32(channels.len() as u32)
            .u32(attachment_indexes.len() as u32)
            .u32(metadata_indexes.len() as u32)
            .u32(chunk_indexes.len() as u32)
            .u64(lo)
            .u64(hi)
            .u32((counts.len() * 10) as u32);
        for &(id, n) in &counts {
            b.u16(id).u64(n);
        }
        self.record(op::STATISTICS, b)?;
        groups.push((op::STATISTICS, start, self.out.position - start));

        if !chunk_indexes.is_empty() {
            let start = self.out.position;
            for c in &chunk_indexes {
                let mut b = self.take_body();
                b.u64(c.start_ns)
                    .u64(c.end_ns)
                    .u64(c.offset)
                    .u64(c.length)
                    .u32((c.message_index_offsets.len() * 10) as u32);
                for &(id, o) in &c.message_index_offsets {
                    b.u16(id).u64(o);
                }
                b.u64(c.message_index_length)
                    .str(self.compression_name)
                    .u64(c.compressed_size)
                    .u64(c.uncompressed_size);
                self.record(op::CHUNK_INDEX, b)?;
            }
            groups.push((op::CHUNK_INDEX, start, self.out.position - start));
        }

        if !attachment_indexes.is_empty() {
            let start = self.out.position;
            for a in &attachment_indexes {
                let mut b = self.take_body();
                b.u64(a.offset)
                    .u64(a.length)
                    .u64(0)
                    .u64(0)
                    .u64(a.data_size)
                    .str(&a.name)
                    .str(&a.media_type);
                self.record(op::ATTACHMENT_INDEX, b)?;
            }
            groups.push((op::ATTACHMENT_INDEX, start, self.out.position - start));
        }

        if !metadata_indexes.is_empty() {
            let start = self.out.position;
            for m in &metadata_indexes {
                let mut b = self.take_body();
                b.u64(m.offset).u64(m.length).str(&m.name);
                self.record(op::METADATA_INDEX, b)?;
            }
            groups.push((op::METADATA_INDEX, start, self.out.position - start));
        }

        let summary_offset_start = self.out.position;
        for &(opcode, start, length) in &groups {
            let mut b = self.take_body();
            b.u8(opcode).u64(start).u64(length);
            self.record(op::SUMMARY_OFFSET, b)?;
        }

        // The footer: its CRC covers everything of it before the CRC itself.
        let mut footer = [0u8; 1 + 8 + 8 + 8];
        footer[0] = op::FOOTER;
        footer[1..9].copy_from_slice(&20u64.to_le_bytes());
        footer[9..17].copy_from_slice(&summary_start.to_le_bytes());
        footer[17..25].copy_from_slice(&summary_offset_start.to_le_bytes());
        self.out.write(&footer)?;
        let summary_crc = std::mem::take(&mut self.out.crc).finalize();
        self.out.write(&summary_crc.to_le_bytes())?;
        self.out.write(::mcap::MAGIC)?;
        self.out
            .inner
            .into_inner()
            .map_err(|e| e.into_error().into())
    }
}
