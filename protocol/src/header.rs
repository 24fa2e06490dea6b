//! The header every data-plane message starts with.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// Sequence number, monotonic send time and trace id of one message.
///
/// A reply echoes the `seq` and `trace_id` of the request it answers, so a requester matches
/// replies to requests and one episode or trial can be followed across processes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::Header"))]
#[repr(C)]
pub struct Header {
    /// Sequence number chosen by the requester; replies echo it.
    pub seq: u64,
    /// `CLOCK_MONOTONIC` time of sending, in ns (comparable between processes on one host).
    pub stamp_ns: u64,
    /// Trace id of the episode or trial this message belongs to (0 = none).
    pub trace_id: u64,
    /// This publisher's count of sends, from 1, stamped by the sender: a recorder finds the
    /// samples it missed by the gaps.
    pub sent: u64,
}

crate::wire_struct!(Header {
    seq: u64,
    stamp_ns: u64,
    trace_id: u64,
    sent: u64
});

impl Header {
    /// A header for request `seq` of trace `trace_id`; the sender stamps the time.
    pub const fn new(seq: u64, trace_id: u64) -> Self {
        Self {
            seq,
            stamp_ns: 0,
            trace_id,
            sent: 0,
        }
    }

    /// The header of a reply to `self`: same seq and trace id, stamped anew by the sender.
    pub const fn reply(&self) -> Self {
        Self {
            seq: self.seq,
            stamp_ns: 0,
            trace_id: self.trace_id,
            sent: 0,
        }
    }
}

/// Implemented by every data-plane payload: access to its [`Header`].
pub trait Message: Copy + core::fmt::Debug + 'static {
    /// The message's header.
    fn header(&self) -> &Header;
    /// The message's header, mutable (the sender stamps the time here).
    fn header_mut(&mut self) -> &mut Header;
}

/// Implements [`Message`] for a struct whose first field is `header: Header`.
#[macro_export]
macro_rules! impl_message {
    ($($t:ty),* $(,)?) => {$(
        impl $crate::header::Message for $t {
            fn header(&self) -> &$crate::Header { &self.header }
            fn header_mut(&mut self) -> &mut $crate::Header { &mut self.header }
        }
    )*};
}
