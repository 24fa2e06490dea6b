//! The receiver thread: reads every datagram, counts and logs the bad ones, posts the good ones.

use std::io::ErrorKind;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use temper_protocol::smart_camera::{self, DatagramError, Reading};

use super::board::ReadingBoard;

/// Bad datagrams logged one by one before the log thins out.
pub const LOG_FIRST: u64 = 5;
/// After [`LOG_FIRST`], one log line per this many bad datagrams.
pub const LOG_EVERY: u64 = 1000;

/// Receive buffer: larger than any valid datagram, so an over-long one is seen as too long
/// rather than silently cut to a valid-looking prefix.
const RECV_BUFFER: usize = 2048;

/// Source IPs whose datagrams are accepted (empty = any).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowList(Vec<IpAddr>);

impl AllowList {
    /// Accepts datagrams from `ips` only; an empty list accepts any source.
    pub fn new(ips: Vec<IpAddr>) -> Self {
        Self(ips.into_iter().map(|ip| ip.to_canonical()).collect())
    }

    /// True when datagrams from `ip` are accepted.
    pub fn allows(&self, ip: IpAddr) -> bool {
        // A dual-stack socket reports IPv4 peers as `::ffff:a.b.c.d`.
        self.0.is_empty() || self.0.contains(&ip.to_canonical())
    }
}

/// Why a datagram was not taken as a reading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The datagram does not parse.
    #[error("malformed datagram: {0}")]
    Malformed(#[from] DatagramError),
    /// The source is not in `allow_from`.
    #[error("datagram from {0}, which is not in `udp.allow_from`")]
    ForeignSource(IpAddr),
}

/// Decides what one datagram from `src` is.
pub fn classify(src: SocketAddr, bytes: &[u8], allow: &AllowList) -> Result<Reading, Rejection> {
    if !allow.allows(src.ip()) {
        return Err(Rejection::ForeignSource(src.ip()));
    }
    Ok(smart_camera::parse(bytes)?)
}

/// Whether the `n`-th (1-based) bad datagram gets a log line: the first few, then one in
/// [`LOG_EVERY`], so a flood cannot flood the log too.
pub fn should_log(n: u64) -> bool {
    n <= LOG_FIRST || n.is_multiple_of(LOG_EVERY)
}

/// What the receiver thread shares with the request side.
#[derive(Debug, Default)]
pub struct Shared {
    /// The latest valid reading.
    pub board: ReadingBoard,
    /// Rejected datagrams since start (malformed or from a foreign source).
    pub malformed: AtomicU64,
    /// Set to stop the thread.
    pub stop: AtomicBool,
}

/// Counts a rejected datagram and logs it if [`should_log`] says so.
fn reject(shared: &Shared, src: SocketAddr, why: &Rejection) {
    let n = shared.malformed.fetch_add(1, Ordering::Relaxed) + 1;
    if should_log(n) {
        if n <= LOG_FIRST {
            tracing::warn!("smart camera: {why} (from {src}; {n} rejected so far)");
        } else {
            tracing::warn!(
                "smart camera: {why} (from {src}; {n} rejected so far, logging one in {LOG_EVERY})"
            );
        }
    }
}

/// The thread body: drains the socket as fast as it can until `shared.stop` is set. Only valid
/// readings touch the board (and wake a waiting request); nothing here is fatal.
///
/// The socket must have a read timeout, so the stop flag is seen when no datagram comes.
pub fn receive_loop(socket: &UdpSocket, allow: &AllowList, shared: &Shared) {
    let mut buf = [0u8; RECV_BUFFER];
    let mut io_errors: u64 = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        match socket.recv_from(&mut buf) {
            Ok((len, src)) => match classify(src, &buf[..len], allow) {
                Ok(reading) => {
                    tracing::trace!("smart camera: {reading:?} from {src}");
                    shared.board.publish(reading);
                }
                Err(why) => reject(shared, src, &why),
            },
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) => {}
            Err(e) => {
                // E.g. an ICMP error queued on the socket; keep listening, but do not spin.
                io_errors += 1;
                if should_log(io_errors) {
                    tracing::warn!("smart camera: receive error ({io_errors} so far): {e}");
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src(ip: &str) -> SocketAddr {
        SocketAddr::new(ip.parse().unwrap(), 4000)
    }

    #[test]
    fn classifies_valid_malformed_and_foreign_datagrams() {
        let any = AllowList::default();
        assert_eq!(
            classify(src("127.0.0.1"), b"1,2,27\n", &any),
            Ok(Reading::Coin {
                x_mm: 1.0,
                y_mm: 2.0,
                diameter_mm: 27.0
            })
        );
        assert_eq!(
            classify(src("127.0.0.1"), b"0,0,0\n", &any),
            Ok(Reading::NoCoin)
        );
        let e = classify(src("127.0.0.1"), b"1,2\n", &any).unwrap_err();
        assert_eq!(e, Rejection::Malformed(DatagramError::FieldCount(2)));
        assert!(e.to_string().contains("expected 3 comma-separated fields"));

        let only = AllowList::new(vec!["192.168.0.7".parse().unwrap()]);
        assert!(classify(src("192.168.0.7"), b"1,2,27", &only).is_ok());
        let e = classify(src("192.168.0.8"), b"1,2,27", &only).unwrap_err();
        assert!(e.to_string().contains("192.168.0.8"), "{e}");
        // An IPv4 peer seen through a dual-stack socket is still the same peer.
        assert!(classify(src("::ffff:192.168.0.7"), b"1,2,27", &only).is_ok());
    }

    #[test]
    fn logs_the_first_few_then_one_in_a_thousand() {
        let logged: Vec<u64> = (1..=5000).filter(|&n| should_log(n)).collect();
        assert_eq!(logged, vec![1, 2, 3, 4, 5, 1000, 2000, 3000, 4000, 5000]);
    }
}
