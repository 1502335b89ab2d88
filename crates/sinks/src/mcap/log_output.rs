//! Where the writer stage sends each formatted message: the MCAP file, the live view, or both.
//!
//! A message is `(channel slot, log_time_ns, bytes)`, the slot being its index in
//! [`schema::channels`]. The file also takes the attachment and metadata records and is
//! finished with a summary; the live view takes only messages.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use super::file_writer::FileWriter;

use super::error::McapSinkError;
use super::schema;
use crate::live::LiveServer;

/// The MCAP file of a log, its channels in the order of [`schema::channels`].
pub(crate) struct McapFile<W: Write> {
    file: FileWriter<W>,
}

impl<W: Write> McapFile<W> {
    /// Adds every channel of [`schema::channels`] to an opened file.
    pub(crate) fn new(mut file: FileWriter<W>) -> Result<Self, McapSinkError> {
        for c in schema::channels() {
            file.add_channel(
                c.topic,
                c.message_encoding,
                c.schema_name,
                c.schema_encoding,
                &c.schema_data,
            )?;
        }
        Ok(Self { file })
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
            f.file.message(slot, log_time_ns, bytes)?;
        }
        Ok(())
    }

    /// A metadata record: the file's alone.
    pub(crate) fn metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), McapSinkError> {
        if let Some(f) = &mut self.file {
            f.file.metadata(name, metadata)?;
        }
        Ok(())
    }

    /// Finishes the file (summary, footer) and gives its writer back; the live view goes on
    /// serving until its owner stops it.
    pub(crate) fn finish(self) -> Result<Option<W>, McapSinkError> {
        let Some(f) = self.file else {
            return Ok(None);
        };
        f.file.finish().map(Some)
    }
}
