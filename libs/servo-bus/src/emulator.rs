//! An emulated bus on a pseudo-terminal: a thread serves a [`Device`] on the master end, and
//! a host client opens the slave end (its path) exactly as it would a USB2Dynamixel.
//!
//! A pseudo-terminal has one opener, so a bus that two host processes drive gets one port
//! each ([`EmulatedBus::add_port`]): two adapters on the same servo chain. Each port frames
//! its own bytes; a packet is served whole under the device's lock, so the hosts' packets
//! interleave only between packets, as on a half-duplex bus whose hosts take turns.

use std::io::{ErrorKind, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

use crate::decoder::Decoder;
use crate::device::{Device, ServoModel};

/// How long the line may stay quiet before a partial packet is given up (a servo's
/// firmware does the same), and how often the thread looks at its stop flag.
const IDLE: Duration = Duration::from_millis(20);

/// The emulator could not start.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    /// No pseudo-terminal.
    #[error("cannot open a pseudo-terminal pair: {0}")]
    Pty(String),
    /// No thread.
    #[error("cannot start the emulator thread: {0}")]
    Thread(String),
}

/// One pseudo-terminal onto the bus and the thread serving it.
struct Port {
    thread: Option<JoinHandle<()>>,
    path: String,
    /// Held so the slave end stays open (a pty master reads EIO while no one holds it).
    slave: Option<TTYPort>,
}

/// A running emulated bus.
pub struct EmulatedBus<M: ServoModel + 'static> {
    device: Arc<Mutex<Device<M>>>,
    stop: Arc<AtomicBool>,
    /// The first is [`EmulatedBus::spawn`]'s; more come from [`EmulatedBus::add_port`].
    ports: Vec<Port>,
}

impl<M: ServoModel + 'static> EmulatedBus<M> {
    /// Opens a pseudo-terminal pair and serves `device` on it.
    pub fn spawn(device: Device<M>) -> Result<Self, EmulatorError> {
        let mut bus = Self {
            device: Arc::new(Mutex::new(device)),
            stop: Arc::new(AtomicBool::new(false)),
            ports: Vec::with_capacity(1),
        };
        bus.add_port()?;
        Ok(bus)
    }

    /// Opens one more pseudo-terminal onto the same bus (its servos, tables and faults) for a
    /// second host; returns its path.
    pub fn add_port(&mut self) -> Result<String, EmulatorError> {
        let (mut master, slave) = TTYPort::pair().map_err(|e| EmulatorError::Pty(e.to_string()))?;
        let path = slave
            .name()
            .ok_or_else(|| EmulatorError::Pty("the slave end has no path".into()))?;
        master
            .set_timeout(IDLE)
            .map_err(|e| EmulatorError::Pty(e.to_string()))?;
        let thread = {
            let (device, stop) = (Arc::clone(&self.device), Arc::clone(&self.stop));
            std::thread::Builder::new()
                .name("servo-bus-emulator".into())
                .spawn(move || serve(&mut master, &device, &stop))
                .map_err(|e| EmulatorError::Thread(e.to_string()))?
        };
        tracing::info!(%path, port = self.ports.len(), "emulated servo bus serving");
        self.ports.push(Port {
            thread: Some(thread),
            path: path.clone(),
            slave: Some(slave),
        });
        Ok(path)
    }

    /// The pseudo-terminal a host opens (`/dev/pts/N`): the first port's.
    pub fn path(&self) -> &str {
        self.ports.first().map_or("", |p| p.path.as_str())
    }

    /// The path of port `index` (0: [`EmulatedBus::path`]), if there is one.
    pub fn port_path(&self, index: usize) -> Option<&str> {
        self.ports.get(index).map(|p| p.path.as_str())
    }

    /// The first port's slave end itself, for a client in this process (then nobody else
    /// holds it).
    pub fn take_port(&mut self) -> Option<Box<dyn SerialPort>> {
        self.ports
            .first_mut()
            .and_then(|p| p.slave.take())
            .map(|p| Box::new(p) as Box<dyn SerialPort>)
    }

    /// The device, to inject faults or look at what it heard. `None` if the serving thread
    /// panicked while holding it.
    pub fn device(&self) -> Option<MutexGuard<'_, Device<M>>> {
        self.device.lock().ok()
    }

    /// Whether every port's serving thread still runs.
    pub fn is_running(&self) -> bool {
        !self.ports.is_empty()
            && self
                .ports
                .iter()
                .all(|p| p.thread.as_ref().is_some_and(|t| !t.is_finished()))
    }

    /// Stops serving and waits for the threads.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for p in &mut self.ports {
            if let Some(t) = p.thread.take()
                && t.join().is_err()
            {
                tracing::warn!("the servo-bus emulator thread panicked");
            }
        }
    }
}

impl<M: ServoModel + 'static> Drop for EmulatedBus<M> {
    fn drop(&mut self) {
        self.stop();
    }
}

fn serve<M: ServoModel>(master: &mut TTYPort, device: &Mutex<Device<M>>, stop: &AtomicBool) {
    let protocol = match device.lock() {
        Ok(d) => d.protocol(),
        Err(_) => return,
    };
    let mut dec = Decoder::new(protocol);
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        match master.read(&mut buf) {
            Ok(n) => dec.push(&buf[..n.min(buf.len())]),
            Err(e) if e.kind() == ErrorKind::TimedOut => {
                // The line went quiet: a partial packet left is noise.
                while dec.pending() > 0 {
                    dec.resync();
                    if !answer(master, device, &mut dec) {
                        return;
                    }
                }
                continue;
            }
            // No one holds the slave end (EIO): wait for a client.
            Err(_) => {
                std::thread::sleep(IDLE);
                continue;
            }
        }
        if !answer(master, device, &mut dec) {
            return;
        }
    }
}

/// Serves every complete packet; false when the device is gone (a poisoned lock).
fn answer<M: ServoModel>(
    master: &mut TTYPort,
    device: &Mutex<Device<M>>,
    dec: &mut Decoder,
) -> bool {
    while let Some(r) = dec.next_frame() {
        let Ok(mut d) = device.lock() else {
            tracing::error!("servo-bus emulator: the device lock is poisoned");
            return false;
        };
        let replies = match r {
            Ok(frame) => d.handle(&frame),
            Err(e) => {
                tracing::debug!("servo-bus emulator: {e}");
                d.heard_bad();
                Vec::new()
            }
        };
        drop(d);
        for reply in replies {
            if let Err(e) = master.write_all(&reply) {
                tracing::debug!("servo-bus emulator: reply not sent: {e}");
            }
        }
    }
    true
}
