//! The live view: the log's topics served to the Foxglove app over its WebSocket protocol
//! while the run simulates (`stopgo run --live`).
//!
//! [`LiveServer`] owns a tokio runtime and a Foxglove [`WebSocketServer`] on a
//! [`Context`] of its own, with one [`RawChannel`] per channel of
//! [`schema::channels`](crate::mcap::schema::channels), in the same slot order. The MCAP
//! sink's writer stage publishes every formatted message to it as it writes it to the file
//! ([`McapSink::create_with_live`](crate::mcap::McapSink::create_with_live)): the same
//! schemas and the same bytes, with `log_time` = round(t · 1e9) ns. Messages go only to the
//! clients subscribed at that moment; a client that connects later sees what follows.
//!
//! A clone is a handle on the same server; [`stop`](LiveServer::stop) ends it for all.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use crate::mcap::schema;

/// Why the live server did not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The runtime behind the server could not be built.
    #[error("live view: cannot start its runtime: {0}")]
    Runtime(#[source] std::io::Error),
    /// A channel was refused by the SDK.
    #[error("live view: channel {topic}: {message}")]
    Channel {
        topic: &'static str,
        message: String,
    },
    /// The address could not be bound (in use, not an address of this host, no permission).
    #[error("live view: cannot listen on {addr}: {message}")]
    Bind { addr: SocketAddr, message: String },
}

struct Inner {
    /// Declared first: dropped before the runtime that runs it.
    handle: Mutex<Option<foxglove::WebSocketServerHandle>>,
    channels: Vec<Arc<RawChannel>>,
    addr: SocketAddr,
    runtime: tokio::runtime::Runtime,
    /// Keeps the channels' context alive as long as the server.
    _context: Arc<Context>,
}

/// A Foxglove WebSocket server of the log's channels (see the [module](self) documentation).
#[derive(Clone)]
pub struct LiveServer {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("addr", &self.inner.addr)
            .finish_non_exhaustive()
    }
}

impl LiveServer {
    /// Binds `addr` (port 0: a free port, see [`local_addr`](Self::local_addr)) and serves the
    /// log's channels under the server name `name`.
    pub fn start(addr: SocketAddr, name: &str) -> Result<Self, LiveError> {
        // Two workers: the sockets never wait for each other, and the machine's cores are
        // the simulation's.
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("stopgo-live")
            .enable_all()
            .build()
            .map_err(LiveError::Runtime)?;
        let context = Context::new();
        let mut channels = Vec::new();
        for spec in schema::channels() {
            let channel = context
                .channel_builder(spec.topic)
                .message_encoding(spec.message_encoding)
                .schema(Schema::new(
                    spec.schema_name,
                    spec.schema_encoding,
                    spec.schema_data,
                ))
                .build_raw()
                .map_err(|e| LiveError::Channel {
                    topic: spec.topic,
                    message: e.to_string(),
                })?;
            channels.push(channel);
        }
        let server = WebSocketServer::new()
            .name(name)
            .context(&context)
            .tokio_runtime(runtime.handle())
            .bind(addr.ip().to_string(), addr.port());
        let handle = runtime
            .block_on(server.start())
            .map_err(|e| LiveError::Bind {
                addr,
                message: e.to_string(),
            })?;
        let addr = SocketAddr::new(addr.ip(), handle.port());
        Ok(Self {
            inner: Arc::new(Inner {
                handle: Mutex::new(Some(handle)),
                channels,
                addr,
                runtime,
                _context: context,
            }),
        })
    }

    /// The address it listens on (the port bound when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.inner.addr
    }

    /// What to type into Foxglove's "Open connection" dialog: `ws://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("ws://{}", self.inner.addr)
    }

    /// Clients connected now.
    pub fn client_count(&self) -> usize {
        match self.inner.handle.lock() {
            Ok(h) => h.as_ref().map_or(0, |h| h.client_count()),
            Err(_) => 0,
        }
    }

    /// Sends one message of channel `slot` (the order of
    /// [`schema::channels`](crate::mcap::schema::channels)) to its subscribers. Never waits: a
    /// client that falls behind loses its oldest messages. A slot out of range is ignored.
    pub fn publish(&self, slot: usize, log_time_ns: u64, bytes: &[u8]) {
        if let Some(channel) = self.inner.channels.get(slot) {
            channel.log_with_meta(bytes, PartialMetadata::with_log_time(log_time_ns));
        }
    }

    /// Stops serving: every client is disconnected. Later calls, and
    /// [`publish`](Self::publish) afterwards, do nothing.
    pub fn stop(&self) {
        let handle = match self.inner.handle.lock() {
            Ok(mut h) => h.take(),
            Err(_) => None,
        };
        if let Some(handle) = handle {
            let shutdown = handle.stop();
            self.inner.runtime.block_on(shutdown.wait());
        }
    }
}

impl Drop for Inner {
    fn drop(&mut self) {
        if let Ok(mut h) = self.handle.lock() {
            if let Some(handle) = h.take() {
                handle.stop().detach_all();
            }
        }
    }
}
