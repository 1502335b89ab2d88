//! Compressing the log's chunks: on the writer's thread, or on a few threads of their own.
//!
//! Compression is most of the writer's work, so whole chunks go to a small pool and come back
//! in the order they went: chunk k to worker k mod n, each worker taking its chunks in turn.
//! A chunk's bytes depend only on its records and the compression settings, so the file is the
//! same on any number of threads.

use std::io::Write;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use super::error::McapSinkError;
use super::LogCompression;

/// The messages of one chunk, before compression.
#[derive(Default)]
pub(crate) struct SealedChunk {
    /// The chunk's records (message records), uncompressed.
    pub(crate) records: Vec<u8>,
    /// Per channel slot: `(log_time, offset of the record in `records`)`.
    pub(crate) index: Vec<Vec<(u64, u64)>>,
    pub(crate) start_ns: u64,
    pub(crate) end_ns: u64,
}

/// A chunk with its compressed records.
pub(crate) struct CompressedChunk {
    pub(crate) sealed: SealedChunk,
    pub(crate) compressed: Vec<u8>,
    /// CRC-32 of the uncompressed records.
    pub(crate) crc: u32,
}

/// One thread's compressor, kept from chunk to chunk (zstd's context is costly to set up).
pub(crate) struct Compressor {
    compression: LogCompression,
    level: u32,
    zstd: Option<zstd::bulk::Compressor<'static>>,
}

impl Compressor {
    pub(crate) fn new(compression: LogCompression, level: u32) -> Result<Self, McapSinkError> {
        let zstd = match compression {
            LogCompression::Zstd => Some(zstd::bulk::Compressor::new(level as i32)?),
            _ => None,
        };
        Ok(Self {
            compression,
            level,
            zstd,
        })
    }

    /// Compresses `sealed` into `out` (cleared first).
    pub(crate) fn compress(
        &mut self,
        sealed: SealedChunk,
        mut out: Vec<u8>,
    ) -> Result<CompressedChunk, McapSinkError> {
        out.clear();
        let crc = crc32fast::hash(&sealed.records);
        match (self.compression, self.zstd.as_mut()) {
            (LogCompression::Zstd, Some(zstd)) => {
                out.reserve(zstd::zstd_safe::compress_bound(sealed.records.len()));
                zstd.compress_to_buffer(&sealed.records, &mut out)?;
            }
            (LogCompression::Lz4, _) => {
                let mut encoder = lz4::EncoderBuilder::new()
                    .level(self.level)
                    // As the `mcap` crate writes them: the chunk has a CRC of its own.
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .build(out)?;
                encoder.write_all(&sealed.records)?;
                let (back, done) = encoder.finish();
                done?;
                out = back;
            }
            _ => out.extend_from_slice(&sealed.records),
        }
        Ok(CompressedChunk {
            sealed,
            compressed: out,
            crc,
        })
    }
}

type Job = (SealedChunk, Vec<u8>);
type Done = Result<CompressedChunk, McapSinkError>;

struct Worker {
    jobs: Option<SyncSender<Job>>,
    done: Receiver<Done>,
    thread: Option<JoinHandle<()>>,
}

/// Chunks compressed on `threads` threads (none: on the caller's), handed back in order.
pub(crate) struct ChunkPool {
    inline: Option<Compressor>,
    workers: Vec<Worker>,
    /// Chunks sent and chunks taken back, counted from the start.
    sent: u64,
    taken: u64,
    /// Finished chunks waiting to be taken (inline compression).
    ready: std::collections::VecDeque<Done>,
}

impl ChunkPool {
    pub(crate) fn new(
        compression: LogCompression,
        level: u32,
        threads: u32,
    ) -> Result<Self, McapSinkError> {
        if threads == 0 {
            return Ok(Self {
                inline: Some(Compressor::new(compression, level)?),
                workers: Vec::new(),
                sent: 0,
                taken: 0,
                ready: Default::default(),
            });
        }
        let mut workers = Vec::new();
        for k in 0..threads {
            let mut compressor = Compressor::new(compression, level)?;
            // Two chunks queued per worker keep it busy while the writer fills the next.
            let (jobs, inbox) = mpsc::sync_channel::<Job>(2);
            let (outbox, done) = mpsc::channel::<Done>();
            let thread = std::thread::Builder::new()
                .name(format!("stopgo-mcap-zip{k}"))
                .spawn(move || {
                    while let Ok((sealed, out)) = inbox.recv() {
                        if outbox.send(compressor.compress(sealed, out)).is_err() {
                            break;
                        }
                    }
                })?;
            workers.push(Worker {
                jobs: Some(jobs),
                done,
                thread: Some(thread),
            });
        }
        Ok(Self {
            inline: None,
            workers,
            sent: 0,
            taken: 0,
            ready: Default::default(),
        })
    }

    /// Chunks sent and not yet taken back.
    pub(crate) fn in_flight(&self) -> u64 {
        self.sent - self.taken
    }

    /// How many chunks may be in flight before [`send`](Self::send) should wait for one.
    pub(crate) fn capacity(&self) -> u64 {
        2 * self.workers.len().max(1) as u64
    }

    /// Starts compressing a chunk into `out`.
    pub(crate) fn send(&mut self, sealed: SealedChunk, out: Vec<u8>) -> Result<(), McapSinkError> {
        if let Some(c) = self.inline.as_mut() {
            self.ready.push_back(c.compress(sealed, out));
        } else {
            let k = (self.sent % self.workers.len() as u64) as usize;
            let sent = self.workers[k]
                .jobs
                .as_ref()
                .is_some_and(|jobs| jobs.send((sealed, out)).is_ok());
            if !sent {
                return Err(McapSinkError::WriterPanicked);
            }
        }
        self.sent += 1;
        Ok(())
    }

    /// The oldest chunk sent, waiting for it; `None` when none is in flight.
    pub(crate) fn take(&mut self) -> Option<Done> {
        if self.in_flight() == 0 {
            return None;
        }
        let done = if self.inline.is_some() {
            self.ready.pop_front()?
        } else {
            let k = (self.taken % self.workers.len() as u64) as usize;
            match self.workers[k].done.recv() {
                Ok(done) => done,
                // The worker panicked.
                Err(_) => Err(McapSinkError::WriterPanicked),
            }
        };
        self.taken += 1;
        Some(done)
    }
}

impl Drop for ChunkPool {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.jobs = None;
        }
        for w in &mut self.workers {
            if let Some(t) = w.thread.take() {
                let _ = t.join();
            }
        }
    }
}
