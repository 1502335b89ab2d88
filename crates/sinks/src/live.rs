//! The live view: the log's topics served to the Foxglove app over its WebSocket protocol
//! while the run simulates (`stopgo run --live`).
//!
//! [`LiveServer`] owns a tokio runtime and a Foxglove [`WebSocketServer`] on a
//! [`Context`] of its own, with one [`RawChannel`] per channel of
//! [`schema::channels`](crate::mcap::schema::channels), in the same slot order. The MCAP
//! sink's writer stage publishes every formatted message to it as it writes it to the file
//! ([`McapSink::create_with_live`](crate::mcap::McapSink::create_with_live)): the same
//! schemas and the same bytes, with `log_time` = round(t · 1e9) ns. Messages go to the
//! clients subscribed at that moment. A client that subscribes later first gets the latest
//! message of each channel but `/events` (so the final frame is on its screen even after the
//! run), then what follows.
//!
//! A clone is a handle on the same server; [`stop`](LiveServer::stop) ends it for all.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use foxglove::websocket::{ChannelView, Client, ServerListener};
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

/// A channel's latest message, if it keeps one: `(kept, Some((log_time_ns, bytes)))`.
type Latest = (bool, Option<(u64, Vec<u8>)>);

/// The channels and the latest message of each, for a client that subscribes late.
struct Channels {
    raw: Vec<Arc<RawChannel>>,
    /// Per slot: whether its latest message is kept, and that message. Locked across a
    /// publish, so a late subscriber never gets an older message after a newer one.
    latest: Mutex<Vec<Latest>>,
}

impl Channels {
    fn publish(&self, slot: usize, log_time_ns: u64, bytes: &[u8]) {
        let Some(channel) = self.raw.get(slot) else {
            return;
        };
        let Ok(mut latest) = self.latest.lock() else {
            return;
        };
        channel.log_with_meta(bytes, PartialMetadata::with_log_time(log_time_ns));
        if let Some((true, kept)) = latest.get_mut(slot) {
            let (ns, buf) = kept.get_or_insert_with(|| (0, Vec::new()));
            *ns = log_time_ns;
            buf.clear();
            buf.extend_from_slice(bytes);
        }
    }
}

impl ServerListener for Channels {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let (Some(sink), Some(slot)) = (
            client.sink_id(),
            self.raw.iter().position(|c| c.id() == channel.id()),
        ) else {
            return;
        };
        let Ok(latest) = self.latest.lock() else {
            return;
        };
        if let Some((_, Some((ns, bytes)))) = latest.get(slot) {
            self.raw[slot].log_with_meta_to_sink(
                bytes,
                PartialMetadata::with_log_time(*ns),
                Some(sink),
            );
        }
    }
}

/// How long [`LiveServer::stop`] waits for its clients to close: a client that never reads,
/// or a socket that never finished its handshake, would otherwise hold the process forever.
pub const STOP_GRACE: Duration = Duration::from_secs(2);

struct Inner {
    /// Declared first: dropped before the runtime that runs it.
    handle: Mutex<Option<foxglove::WebSocketServerHandle>>,
    channels: Arc<Channels>,
    addr: SocketAddr,
    /// Taken on drop, to shut down without waiting on a stuck client's task.
    runtime: Option<tokio::runtime::Runtime>,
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
        let mut raw = Vec::new();
        let mut latest = Vec::new();
        for spec in schema::channels() {
            // An event is news once: replaying the last one to a late client would repeat it.
            latest.push((spec.topic != schema::EVENTS_TOPIC, None));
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
            raw.push(channel);
        }
        let channels = Arc::new(Channels {
            raw,
            latest: Mutex::new(latest),
        });
        let server = WebSocketServer::new()
            .name(name)
            .context(&context)
            .listener(channels.clone())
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
                runtime: Some(runtime),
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
    /// [`schema::channels`](crate::mcap::schema::channels)) to its subscribers, and keeps it
    /// for later ones (but on `/events`). Never waits on a client: one that falls behind
    /// loses its oldest messages. A slot out of range is ignored.
    pub fn publish(&self, slot: usize, log_time_ns: u64, bytes: &[u8]) {
        self.inner.channels.publish(slot, log_time_ns, bytes);
    }

    /// Stops serving: every client is disconnected, waiting at most [`STOP_GRACE`] for
    /// them to close (what is left then is dropped with the runtime). Later calls, and
    /// [`publish`](Self::publish) afterwards, do nothing.
    pub fn stop(&self) {
        let handle = match self.inner.handle.lock() {
            Ok(mut h) => h.take(),
            Err(_) => None,
        };
        let (Some(handle), Some(runtime)) = (handle, self.inner.runtime.as_ref()) else {
            return;
        };
        let shutdown = handle.stop();
        let _ = runtime.block_on(async { tokio::time::timeout(STOP_GRACE, shutdown.wait()).await });
    }
}

impl Drop for Inner {
    fn drop(&mut self) {
        if let Ok(mut h) = self.handle.lock() {
            if let Some(handle) = h.take() {
                handle.stop().detach_all();
            }
        }
        // A task stuck on a client must not hold the process: give the tasks a moment,
        // then leave them.
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_timeout(STOP_GRACE);
        }
    }
}
