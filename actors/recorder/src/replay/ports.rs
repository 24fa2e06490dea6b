//! The services of an actor under replay, seen from the replay: an input is sent from its
//! recorded bytes, an output is read and put in comparable form.
//!
//! Comparable form: the exact bytes with the transport's own fields cleared (the send time
//! and the publisher's count, which a fresh process stamps anew); a report with its process
//! id cleared. Everything the actor decided stays.

use std::time::Duration;

use serde_json::Value;
use temper_protocol::control::{Report, ReportTopic, RigReport};
use temper_protocol::frame::{FRAME_PATH, FrameHeader};
use temper_protocol::header::Message;
use temper_protocol::wire::{self, Wire};
use temper_protocol::{Topic, codec};
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::slice_channel::{EDGES_PATH, SliceReceiver, SliceSender};
use temper_runtime::{Actor, ControlReceiver, Receiver, RuntimeError, Sender};

use super::ReplayError;
pub use crate::topics::FRAME_HEADER_BYTES;
use crate::topics::{REPORTS_PATH, points_of, slice_bytes, slice_parts};

/// A message in comparable form, and the same for people.
pub struct Comparable {
    /// The bytes compared.
    pub bytes: Vec<u8>,
    /// Its fields.
    pub json: Value,
    /// Its trace id (0 for reports).
    pub trace_id: u64,
    /// Its header's `seq` (0 for reports).
    pub seq: u64,
}

impl Comparable {
    /// The same with its header's `seq` cleared: a request's `seq` is its sender's own count,
    /// which a fresh process starts anew (a typed payload's wire form begins with its
    /// header, and the header with `seq`).
    pub fn without_seq(mut self) -> Self {
        if let Some(seq) = self.bytes.get_mut(..8) {
            seq.fill(0);
        }
        if let Some(seq) = self.json.pointer_mut("/header/seq") {
            *seq = Value::from(0);
        }
        self
    }
}

/// One service of the replayed actor.
pub trait Port {
    /// Its path below the rig.
    fn path(&self) -> &'static str;
    /// An input: sends a recorded message, with its header's `seq` replaced if given (an
    /// output ignores it).
    fn send(&self, _raw: &[u8], _seq: Option<u64>) -> Result<(), ReplayError> {
        Ok(())
    }
    /// An input: waits until the actor reads this service.
    fn wait_ready(&self, _actor: &Actor, _timeout: Duration) -> Result<(), ReplayError> {
        Ok(())
    }
    /// An output: the actor's next message here, if one is queued (an input has none).
    fn recv(&self) -> Result<Option<Comparable>, ReplayError> {
        Ok(None)
    }
    /// The recorded message in comparable form.
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError>;
}

fn bad(path: &str, e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Recording(format!("a recorded `{path}` message does not decode: {e}"))
}

fn ipc(e: RuntimeError) -> ReplayError {
    ReplayError::Ipc(e.to_string())
}

/// A typed message in comparable form.
fn typed_comparable<P: Wire + Message>(mut msg: P) -> Comparable {
    let h = msg.header_mut();
    h.stamp_ns = 0;
    h.sent = 0;
    let (trace_id, seq) = (h.trace_id, h.seq);
    Comparable {
        bytes: wire::to_bytes(&msg),
        json: msg.json(),
        trace_id,
        seq,
    }
}

fn typed_recorded<P: Wire + Message>(path: &str, raw: &[u8]) -> Result<Comparable, ReplayError> {
    let msg: P = wire::from_bytes(raw).map_err(|e| bad(path, e))?;
    Ok(typed_comparable(msg))
}

/// An input the replay sends on a typed topic.
pub struct TypedIn<T: Topic>(Sender<T>);
/// An output the replay reads on a typed topic.
pub struct TypedOut<T: Topic>(Receiver<T>);

/// Opens topic `T` as an input.
pub fn typed_in<T: Topic + 'static>(actor: &Actor) -> Result<Box<dyn Port>, ReplayError>
where
    T::Payload: Wire,
{
    Ok(Box::new(TypedIn(
        Sender::<T>::open(actor, Role::Serve).map_err(ipc)?,
    )))
}

/// Opens topic `T` as an output.
pub fn typed_out<T: Topic + 'static>(actor: &Actor) -> Result<Box<dyn Port>, ReplayError>
where
    T::Payload: Wire,
{
    Ok(Box::new(TypedOut(
        Receiver::<T>::open(actor, Role::Serve).map_err(ipc)?,
    )))
}

impl<T: Topic> Port for TypedIn<T>
where
    T::Payload: Wire,
{
    fn path(&self) -> &'static str {
        T::PATH
    }
    fn send(&self, raw: &[u8], seq: Option<u64>) -> Result<(), ReplayError> {
        let mut msg: T::Payload = wire::from_bytes(raw).map_err(|e| bad(T::PATH, e))?;
        if let Some(seq) = seq {
            msg.header_mut().seq = seq;
        }
        self.0.send(msg).map_err(ipc)?;
        Ok(())
    }
    fn wait_ready(&self, actor: &Actor, timeout: Duration) -> Result<(), ReplayError> {
        self.0.wait_for_receiver(actor, timeout).map_err(ipc)
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        typed_recorded::<T::Payload>(T::PATH, raw)
    }
}

impl<T: Topic> Port for TypedOut<T>
where
    T::Payload: Wire,
{
    fn path(&self) -> &'static str {
        T::PATH
    }
    fn recv(&self) -> Result<Option<Comparable>, ReplayError> {
        Ok(self.0.try_recv().map_err(ipc)?.map(typed_comparable))
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        typed_recorded::<T::Payload>(T::PATH, raw)
    }
}

/// A slice's recorded bytes: its header and points.
pub fn split_slice(path: &str, raw: &[u8]) -> Result<(FrameHeader, Vec<[f32; 3]>), ReplayError> {
    let (header, points) = slice_parts(raw).ok_or_else(|| {
        bad(
            path,
            format!(
                "{} bytes are not a frame header and whole points",
                raw.len()
            ),
        )
    })?;
    Ok((header, points_of(points).collect()))
}

fn slice_comparable(mut header: FrameHeader, points: &[[f32; 3]]) -> Comparable {
    header.header.stamp_ns = 0;
    header.header.sent = 0;
    let mut json = header.json();
    json["points"] = Value::from(points.len());
    Comparable {
        bytes: slice_bytes(&header, points),
        json,
        trace_id: header.header.trace_id,
        seq: header.header.seq,
    }
}

fn slice_recorded(path: &str, raw: &[u8]) -> Result<Comparable, ReplayError> {
    let (h, p) = split_slice(path, raw)?;
    Ok(slice_comparable(h, &p))
}

/// Depth frames the replay sends (in place of the camera).
pub struct FramesIn(FrameSender);

impl FramesIn {
    /// Opens the rig's frame service for frames of up to `max_points`.
    pub fn open(actor: &Actor, max_points: usize) -> Result<Box<dyn Port>, ReplayError> {
        Ok(Box::new(Self(
            FrameSender::open(actor, max_points.max(1)).map_err(ipc)?,
        )))
    }
}

impl Port for FramesIn {
    fn path(&self) -> &'static str {
        FRAME_PATH
    }
    fn send(&self, raw: &[u8], _seq: Option<u64>) -> Result<(), ReplayError> {
        let (header, points) = split_slice(FRAME_PATH, raw)?;
        if points.len() != header.width as usize * header.height as usize {
            return Err(bad(FRAME_PATH, "its points are not width × height"));
        }
        self.0.send_with(header, |i| points[i]).map_err(ipc)?;
        Ok(())
    }
    fn wait_ready(&self, actor: &Actor, timeout: Duration) -> Result<(), ReplayError> {
        self.0.wait_for_receiver(actor, timeout).map_err(ipc)
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        slice_recorded(FRAME_PATH, raw)
    }
}

/// Edge clouds the replay sends (in place of perception).
pub struct EdgesIn(SliceSender<FrameHeader>);

impl EdgesIn {
    /// Opens the rig's edge-cloud service.
    pub fn open(actor: &Actor) -> Result<Box<dyn Port>, ReplayError> {
        Ok(Box::new(Self(
            SliceSender::open(actor, EDGES_PATH, 8192).map_err(ipc)?,
        )))
    }
}

impl Port for EdgesIn {
    fn path(&self) -> &'static str {
        EDGES_PATH
    }
    fn send(&self, raw: &[u8], _seq: Option<u64>) -> Result<(), ReplayError> {
        let (header, points) = split_slice(EDGES_PATH, raw)?;
        self.0
            .send_with(header, points.len(), |i| points[i])
            .map_err(ipc)?;
        Ok(())
    }
    fn wait_ready(&self, actor: &Actor, timeout: Duration) -> Result<(), ReplayError> {
        self.0.wait_for_receiver(actor, timeout).map_err(ipc)
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        slice_recorded(EDGES_PATH, raw)
    }
}

/// Edge clouds the replay reads (from perception).
pub struct EdgesOut(SliceReceiver<FrameHeader>);

impl EdgesOut {
    /// Opens the rig's edge-cloud service.
    pub fn open(actor: &Actor) -> Result<Box<dyn Port>, ReplayError> {
        Ok(Box::new(Self(
            SliceReceiver::open(actor, EDGES_PATH, Role::Serve).map_err(ipc)?,
        )))
    }
}

impl Port for EdgesOut {
    fn path(&self) -> &'static str {
        EDGES_PATH
    }
    fn recv(&self) -> Result<Option<Comparable>, ReplayError> {
        Ok(self
            .0
            .try_recv()
            .map_err(ipc)?
            .map(|s| slice_comparable(*s.header(), s.points())))
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        slice_recorded(EDGES_PATH, raw)
    }
}

/// A learner's reports, read in place of the orchestrator.
pub struct ReportsOut(ControlReceiver<ReportTopic>);

impl ReportsOut {
    /// Serves the deployment's reports topic.
    pub fn open(actor: &Actor) -> Result<Box<dyn Port>, ReplayError> {
        Ok(Box::new(Self(
            ControlReceiver::open(actor, Role::Serve).map_err(ipc)?,
        )))
    }
}

fn report_comparable(mut r: Report) -> Comparable {
    if let Report::Started { pid, .. } = &mut r {
        *pid = 0;
    }
    Comparable {
        bytes: codec::encode(&r).unwrap_or_default(),
        json: serde_json::to_value(&r).unwrap_or_default(),
        trace_id: 0,
        seq: 0,
    }
}

impl Port for ReportsOut {
    fn path(&self) -> &'static str {
        REPORTS_PATH
    }
    fn recv(&self) -> Result<Option<Comparable>, ReplayError> {
        match self.0.try_recv().map_err(ipc)? {
            None => Ok(None),
            Some(Ok(r)) => Ok(Some(report_comparable(r))),
            Some(Err(e)) => Err(ReplayError::Ipc(format!("a report did not decode: {e}"))),
        }
    }
    fn recorded(&self, raw: &[u8]) -> Result<Comparable, ReplayError> {
        let r: RigReport = codec::decode(raw).map_err(|e| bad(REPORTS_PATH, e))?;
        Ok(report_comparable(r.report))
    }
}
