//! `sbw run --live [ADDR]` and `sbw simulate --realtime --live [ADDR]`:
//! the loop's channels served over the Foxglove WebSocket protocol (the
//! `foxglove` SDK's server), for the Foxglove app, Lichtblick or any
//! client of the protocol.
//!
//! The 1 kHz loop does not publish: it pushes fixed-size records into the
//! logger's preallocated ring as for the log files (never blocking; a
//! full ring drops the record and counts it, reported with the run). The
//! logger thread hands each record to a [`RecordTap`] that encodes it as
//! a JSON message and logs it on the record's channel; the SDK queues it
//! per subscribed client (a bounded backlog: the oldest messages of a slow
//! client are dropped there, not in the loop). Every signal topic of the
//! log is a channel with its JSON schema — `/measurement`, `/command`,
//! `/controller`, `/excitation`, `/plant`, the period's timing
//! `/latency` and (`sbw run`) the supervisor's `/supervisor`
//! ([`period_topics`](super::period_topics)) — plus `/can/rx` and
//! `/can/tx` (the raw frames, sent only to clients that subscribe to
//! them). `sbw simulate` serves the same channels but `/supervisor` and
//! the frames (it has no bus).
//!
//! # Per-client drops: not observable through the SDK
//!
//! The SDK (0.25.3) gives each client a bounded queue of 1024 messages
//! (`message_backlog_size`, across all of the client's channels) and,
//! when it is full, drops the oldest message to make room
//! (`connected_client/send_lossy.rs`). The count of dropped messages is
//! computed there but discarded: the only trace is a `tracing` line
//! ("outbox for client … full") throttled to one per 30 s, and no public
//! API (neither `WebSocketServerHandle` nor `ServerListener`) reports it.
//! So the run reports the ring's drops (exact) and the messages handed to
//! the server ([`Live::published`]), not the per-client drops; a client
//! sees its own as gaps in a 1 kHz channel's `log_time` (the test measures
//! them so). At 1 kHz `sbw run` publishes about 10 messages per
//! millisecond (7 signal topics and the frames) to a client subscribed to
//! everything: 1024 messages are ~100 ms of backlog before a stalled
//! client loses messages (the kernel's socket buffers hold more first).
//!
//! # Subprotocol
//!
//! The SDK's server accepts only the subprotocol `foxglove.sdk.v1`
//! (`websocket/handshake.rs`): a client that offers it among others gets
//! it (Lichtblick and the Foxglove app offer `foxglove.websocket.v1` and
//! `foxglove.sdk.v1`), one that offers only the older name
//! `foxglove.websocket.v1` (the name issue 20 gives) is refused with HTTP
//! 400. The SDK is kept rather than a server of our own for the older
//! name: the clients that matter offer both names.
//! `tests/python/test_live.py` checks both offers.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use foxglove::websocket::Capability;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use sbw::can::log::thread::{Record, RecordTap, FRAME_CHANNELS};
use sbw::can::log::Channel;

use super::Error;

/// The default `--live` address.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// A running live view.
pub struct Live {
    server: foxglove::WebSocketServerHandle,
    published: Arc<AtomicU64>,
    _ctx: Arc<Context>,
    /// The address it listens on.
    pub addr: String,
}

impl Live {
    /// Messages handed to the server (before its per-client queues).
    #[must_use]
    pub fn published(&self) -> u64 {
        self.published.load(Ordering::Relaxed)
    }

    /// Stop the server (clients are disconnected).
    pub fn stop(self) {
        let _ = self.server.stop();
    }

    /// Print what was published and stop the server (the end of a run).
    pub fn report_and_stop(self) {
        println!(
            "live: {} messages published on ws://{} (ring drops are in the log line above; the SDK does not report its per-client queue drops)",
            self.published(),
            self.addr
        );
        self.stop();
    }
}

/// Start the server on `addr` (`HOST:PORT`) with the frame channels and
/// `signals`, and return it and the tap for the logger.
pub fn start(addr: &str, signals: &[Channel]) -> Result<(Live, RecordTap), Error> {
    let (host, port) = addr
        .rsplit_once(':')
        .and_then(|(h, p)| p.parse::<u16>().ok().map(|p| (h.to_string(), p)))
        .ok_or_else(|| format!("--live {addr}: expected HOST:PORT, e.g. {DEFAULT_ADDR}"))?;
    let ctx = Context::new();
    let mut all: Vec<Channel> = FRAME_CHANNELS.to_vec();
    all.extend_from_slice(signals);
    let mut channels: Vec<(Arc<RawChannel>, &'static [&'static str])> = Vec::new();
    for ch in &all {
        let schema = Schema::new(
            ch.topic.trim_start_matches('/'),
            "jsonschema",
            ch.json_schema().into_bytes(),
        );
        let raw = ChannelBuilder::new(ch.topic)
            .context(&ctx)
            .message_encoding("json")
            .schema(schema)
            .build_raw()
            .map_err(|e| format!("--live: channel {}: {e}", ch.topic))?;
        channels.push((raw, ch.fields));
    }
    let server = WebSocketServer::new()
        .name("sbw")
        .context(&ctx)
        .bind(host.clone(), port)
        .capabilities([Capability::Time])
        .start_blocking()
        .map_err(|e| format!("--live {addr}: cannot start the WebSocket server: {e}"))?;
    let bound = server.port();
    let published = Arc::new(AtomicU64::new(0));
    let count = Arc::clone(&published);
    // The channels hold their context weakly: the tap keeps it alive.
    let keep = Arc::clone(&ctx);
    let tap = RecordTap(Arc::new(move |r: &Record| {
        let _ = &keep;
        let (t, ci, values): (_, usize, Vec<f64>) = match r {
            Record::Frame {
                t,
                direction,
                frame,
            } => {
                let mut v = vec![
                    f64::from(frame.raw_id()),
                    f64::from(u8::from(frame.is_extended())),
                    f64::from(u8::from(frame.is_remote_frame())),
                    frame.dlc() as f64,
                ];
                v.extend(frame.data_padded().iter().map(|b| f64::from(*b)));
                let ci = match direction {
                    sbw::can::log::candump::Direction::Rx => 0,
                    sbw::can::log::candump::Direction::Tx => 1,
                };
                (*t, ci, v)
            }
            Record::Signal {
                t,
                channel,
                len,
                values,
            } => (
                *t,
                FRAME_CHANNELS.len() + usize::from(*channel),
                values[..usize::from(*len)].to_vec(),
            ),
        };
        let Some((raw, fields)) = channels.get(ci) else {
            return;
        };
        let mut msg = String::with_capacity(16 * fields.len() + 2);
        msg.push('{');
        for (i, (f, v)) in fields.iter().zip(&values).enumerate() {
            if i > 0 {
                msg.push(',');
            }
            if v.is_finite() {
                msg.push_str(&format!("\"{f}\":{v:?}"));
            } else {
                msg.push_str(&format!("\"{f}\":null"));
            }
        }
        msg.push('}');
        raw.log_with_meta(
            msg.as_bytes(),
            PartialMetadata {
                log_time: Some(t.as_nanos() as u64),
            },
        );
        count.fetch_add(1, Ordering::Relaxed);
    }));
    Ok((
        Live {
            server,
            published,
            _ctx: ctx,
            addr: format!("{host}:{bound}"),
        },
        tap,
    ))
}
