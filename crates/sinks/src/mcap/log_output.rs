//! Where the writer stage sends each formatted message: the MCAP file, the live view, or both.
//!
//! A message is `(channel slot, log_time_ns, bytes)`, the slot being its index in
//! [`schema::channels`]. The file also takes the attachment and metadata records and is
//! finished with a summary; the live view takes only messages.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};

use ::mcap::records::{MessageHeader, Metadata};

use super::error::McapSinkError;
use super::schema;
use crate::live::LiveServer;

/// The MCAP file of a log: the writer and each channel's id and next sequence number.
pub(crate) struct McapFile<W: Write + Seek> {
    mcap: ::mcap::Writer<BufWriter<W>>,
    channel_ids: Vec<u16>,
    sequences: Vec<u32>,
}

impl<W: Write + Seek> McapFile<W> {
    /// Adds every channel of [`schema::channels`] to an opened writer.
    pub(crate) fn new(mut mcap: ::mcap::Writer<BufWriter<W>>) -> Result<Self, McapSinkError> {
        let mut channel_ids = Vec::new();
        for c in schema::channels() {
            let schema_id = mcap.add_schema(c.schema_name, c.schema_encoding, &c.schema_data)?;
            channel_ids.push(mcap.add_channel(
                schema_id,
                c.topic,
                c.message_encoding,
                &BTreeMap::new(),
            )?);
        }
        let sequences = vec![0; channel_ids.len()];
        Ok(Self {
            mcap,
            channel_ids,
            sequences,
        })
    }
}

/// The outputs of the writer stage; at least one of the two.
pub(crate) struct LogOutput<W: Write + Seek> {
    file: Option<McapFile<W>>,
    live: Option<LiveServer>,
}

impl<W: Write + Seek> LogOutput<W> {
    pub(crate) fn new(file: Option<McapFile<W>>, live: Option<LiveServer>) -> Self {
        Self { file, live }
    }

    /// One message to every output.
    pub(crate) fn message(
        &mut self,
        slot: usize,
        log_time_ns: u64,
        bytes: &[u8],
    ) -> Result<(), McapSinkError> {
        if let Some(live) = &self.live {
            live.publish(slot, log_time_ns, bytes);
        }
        if let Some(f) = &mut self.file {
            let Some(&channel_id) = f.channel_ids.get(slot) else {
                return Err(McapSinkError::Order("a message on a channel the log lacks"));
            };
            let header = MessageHeader {
                channel_id,
                sequence: f.sequences[slot],
                log_time: log_time_ns,
                publish_time: log_time_ns,
            };
            f.sequences[slot] = f.sequences[slot].wrapping_add(1);
            f.mcap.write_to_known_channel(&header, bytes)?;
        }
        Ok(())
    }

    /// A metadata record: the file's alone.
    pub(crate) fn metadata(&mut self, metadata: &Metadata) -> Result<(), McapSinkError> {
        if let Some(f) = &mut self.file {
            f.mcap.write_metadata(metadata)?;
        }
        Ok(())
    }

    /// Finishes the file (summary, footer) and gives its writer back; the live view goes on
    /// serving until its owner stops it.
    pub(crate) fn finish(self) -> Result<Option<W>, McapSinkError> {
        let Some(mut f) = self.file else {
            return Ok(None);
        };
        f.mcap.finish()?;
        let buffered = f.mcap.into_inner();
        buffered
            .into_inner()
            .map(Some)
            .map_err(|e| e.into_error().into())
    }
}
