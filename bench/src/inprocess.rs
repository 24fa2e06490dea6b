//! The lower bound: the same exchange in one process as a plain function call. The request
//! is written into a buffer, the "peer" function reads all of it and writes its 64 B reply,
//! and the caller reads the reply: the payload work of every other path, with no transport.

use crate::measure::{RoundTrip, Summary, measure};
use crate::path::PathSpec;
use crate::payload::{REPLY_BYTES, checksum, expected_checksum, fill, verify};
use crate::{BenchError, Context};

/// What the peer function returns: the seq it answered and the checksum it read.
#[derive(Debug, Clone, Copy)]
struct Ack {
    seq: u64,
    checksum: u64,
}

/// The peer as a function; never inlined, so it is a real call as in a one-process program.
#[inline(never)]
fn echo(request: &[u8], seq: u64, reply: &mut [u8]) -> Ack {
    let sum = checksum(request);
    fill(reply, seq);
    Ack { seq, checksum: sum }
}

struct Call {
    request: Vec<u8>,
    reply: Vec<u8>,
    name: String,
}

impl RoundTrip for Call {
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        fill(&mut self.request, seq);
        let ack =
            std::hint::black_box(echo)(std::hint::black_box(&self.request), seq, &mut self.reply);
        let corrupt = |detail| BenchError::Corrupt {
            path: self.name.clone(),
            seq,
            detail,
        };
        verify(seq, self.request.len(), ack.seq, ack.checksum)
            .map_err(|m| corrupt(m.to_string()))?;
        let read = checksum(std::hint::black_box(&self.reply));
        if read != expected_checksum(REPLY_BYTES, seq) {
            return Err(corrupt(format!("reply checksum {read}")));
        }
        Ok(())
    }
}

/// Measures the one-process call for `spec.size` bytes.
pub fn measure_path(spec: &PathSpec, ctx: &Context) -> Result<Summary, BenchError> {
    let mut rt = Call {
        request: vec![0; spec.size],
        reply: vec![0; REPLY_BYTES],
        name: spec.name(),
    };
    measure(&mut rt, ctx.warmup, spec.samples)
}
