//! zenoh's transport refusals, tapped from its log: a peer refused in the user-password
//! handshake (see [`crate::credentials`]) is named only in a debug line of zenoh's. The
//! [`layer`] watches those lines and hands each to every [`subscribe`]r, so the orchestrator
//! journals the refusal and a refused agent exits saying why, instead of either side waiting
//! in silence. A zenoh upgrade that rewords these lines fails the multi-host tests, loudly.

use std::sync::Mutex;

use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};
use tracing::field::{Field, Visit};
use tracing_subscriber::filter::{Filtered, Targets};
use tracing_subscriber::layer::{Context, Layer};

/// Who hears refusals.
static SUBSCRIBERS: Mutex<Vec<UnboundedSender<String>>> = Mutex::new(Vec::new());

/// The refusals zenoh logs from now on, one line each.
pub fn subscribe() -> UnboundedReceiver<String> {
    let (tx, rx) = unbounded_channel();
    SUBSCRIBERS.lock().expect("the refusals' lock").push(tx);
    rx
}

/// Whether a line of zenoh's log is a refused user-password handshake: on the listener's side
/// the reason, on the dialer's the close that answered its handshake.
pub fn is_refusal(line: &str) -> bool {
    let listener = line.contains("UsrPwd extension")
        && ["Invalid user", "Invalid password", "Expected extension"]
            .iter()
            .any(|w| line.contains(w));
    let dialer = line.contains("Received a close message")
        && (line.contains("in response to an OpenSyn")
            || line.contains("in response to an InitSyn"));
    listener || dialer
}

/// The line without zenoh's source location (`… at /path/file.rs:424.`) and link details.
pub fn reason(line: &str) -> &str {
    let line = line.split(" at /").next().unwrap_or(line);
    line.split(" on: ")
        .next()
        .unwrap_or(line)
        .trim_end_matches('.')
}

/// The tap, for the binary's tracing subscriber: zenoh's transport at debug level, whatever
/// the subscriber's own filter shows.
pub fn layer<S: tracing::Subscriber>() -> Filtered<Tap, Targets, S> {
    // Only the session handshakes: a wider target would have zenoh format every debug line
    // of its data path for this layer.
    Tap.with_filter(Targets::new().with_target(
        "zenoh_transport::unicast::establishment",
        tracing::Level::DEBUG,
    ))
}

/// The layer behind [`layer`].
pub struct Tap;

struct Message(String);

impl Visit for Message {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.0 = format!("{value:?}");
        }
    }
}

impl<S: tracing::Subscriber> Layer<S> for Tap {
    fn on_event(&self, event: &tracing::Event<'_>, _: Context<'_, S>) {
        let mut m = Message(String::new());
        event.record(&mut m);
        if is_refusal(&m.0) {
            let line = reason(&m.0).to_string();
            let mut subs = SUBSCRIBERS.lock().expect("the refusals' lock");
            subs.retain(|tx| tx.send(line.clone()).is_ok());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_refused_handshakes_count() {
        assert!(is_refusal(
            "UsrPwd extension - Recv OpenSyn. Invalid password."
        ));
        assert!(is_refusal(
            "UsrPwd extension - Recv InitSyn. Expected extension."
        ));
        assert!(!is_refusal(
            "UsrPwd extension - From config. User-password has been configured."
        ));
        assert!(!is_refusal("Invalid password"));
        let dialer = "Received a close message (reason GENERIC) in response to an OpenSyn on: \
                      TransportLinkUnicast { .. } at /src/open.rs:526.";
        assert!(is_refusal(dialer));
        assert_eq!(
            reason(dialer),
            "Received a close message (reason GENERIC) in response to an OpenSyn"
        );
        assert_eq!(
            reason("UsrPwd extension - Recv OpenSyn. Invalid password. at /x/usrpwd.rs:424."),
            "UsrPwd extension - Recv OpenSyn. Invalid password"
        );
    }

    #[test]
    fn a_refusal_logged_reaches_every_subscriber() {
        use tracing_subscriber::layer::SubscriberExt;
        let mut a = subscribe();
        let mut b = subscribe();
        let subscriber = tracing_subscriber::registry().with(layer());
        tracing::subscriber::with_default(subscriber, || {
            tracing::debug!(target: "zenoh_transport::unicast::establishment::accept", "UsrPwd extension - Recv OpenSyn. Invalid password.");
            tracing::debug!(target: "zenoh_transport::unicast::establishment::accept", "something else");
            tracing::debug!(target: "temper", "UsrPwd extension - Recv OpenSyn. Invalid password.");
        });
        for rx in [&mut a, &mut b] {
            assert_eq!(
                rx.try_recv().unwrap(),
                "UsrPwd extension - Recv OpenSyn. Invalid password"
            );
            assert!(rx.try_recv().is_err(), "one refusal, from zenoh only");
        }
    }
}
