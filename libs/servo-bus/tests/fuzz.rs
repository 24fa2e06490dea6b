//! Fuzz-style tests, seeded: random bytes into the device's instruction parser and into the
//! host's status parsing never panic, and both resynchronise on the next good packet.

use std::io::{self, Read, Write};
use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits};
use temper_protocol::seed::{Stream, derive};
use temper_servo_bus::{
    Addresses, BusClient, BusConfig, Decoder, Device, IdealServos, PING, Protocol, READ, encode,
    encode_status,
};

fn rng(index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive(0x5e27_0b05, Stream::Order, index))
}

/// Random bytes, heavy on the header bytes so that false headers are common.
fn noise(r: &mut ChaCha8Rng, len: usize, with_ff: bool) -> Vec<u8> {
    (0..len)
        .map(|_| match r.random_range(0..6) {
            0 if with_ff => 0xFF,
            1 => 0xFD,
            2 => 0x00,
            _ => r.random_range(0..=0xFE),
        })
        .collect()
}

#[test]
fn the_device_parser_survives_random_bytes_and_resynchronises() {
    for p in [Protocol::V1, Protocol::V2] {
        let mut device = Device::new(p, Addresses::MX28_V1, IdealServos::new(&[1, 2], 2048))
            .unwrap_or_else(|e| panic!("{e}"));
        for case in 0..2000 {
            let mut r = rng(case);
            let len = r.random_range(0..400);
            let bytes = noise(&mut r, len, true);
            let mut dec = Decoder::new(p);
            for chunk in bytes.chunks(r.random_range(1..64)) {
                dec.push(chunk);
                while let Some(f) = dec.next_frame() {
                    if let Ok(frame) = f {
                        device.handle(&frame);
                    }
                }
            }
            // Noise with no 0xFF holds no header: the good packet after it is found.
            let quiet = noise(&mut r, len, false);
            let good = encode(p, 2, READ, &read_params(p)).unwrap_or_default();
            let mut dec = Decoder::new(p);
            dec.push(&bytes);
            dec.push(&quiet);
            dec.push(&good);
            let mut found = false;
            for _ in 0..2000 {
                match dec.next_frame() {
                    Some(Ok(f)) if f.id == 2 && f.code == READ => found = true,
                    Some(_) => {}
                    None if dec.pending() == 0 => break,
                    // The line goes quiet: give up the partial header and rescan.
                    None => dec.resync(),
                }
            }
            assert!(found, "{p:?} case {case}: the good packet was lost");
        }
        assert!(device.heard().packets > 0 || device.heard().bad == 0);
    }
}

fn read_params(p: Protocol) -> Vec<u8> {
    match p {
        Protocol::V1 => vec![36, 2],
        Protocol::V2 => vec![36, 0, 2, 0],
    }
}

/// A serial port whose replies are scripted: each instruction written is answered with
/// random bytes, then (sometimes) the real status packet.
struct ScriptedPort {
    protocol: Protocol,
    rng: ChaCha8Rng,
    inbox: Vec<u8>,
    clean: bool,
}

impl ScriptedPort {
    fn answer(&mut self, written: &[u8]) {
        let mut dec = Decoder::new(self.protocol);
        dec.push(written);
        let Some(Ok(frame)) = dec.next_frame() else {
            return;
        };
        // A READ gets as many bytes as it asked for, present position 2048 first.
        let asked = match self.protocol {
            Protocol::V1 => frame.params.get(1).copied().unwrap_or(0),
            Protocol::V2 => frame.params.get(2).copied().unwrap_or(0),
        };
        let mut params = vec![0u8; usize::from(asked)];
        if let Some(b) = params.get_mut(1) {
            *b = 0x08;
        }
        if (self.protocol, frame.code) == (Protocol::V2, PING) {
            params = vec![29, 0, 1];
        }
        let good = encode_status(self.protocol, frame.id, 0, &params).unwrap_or_default();
        if self.clean {
            self.inbox.extend(good);
            return;
        }
        let len = self.rng.random_range(0..48);
        let junk = noise(&mut self.rng, len, true);
        self.inbox.extend(junk);
        if self.rng.random_bool(0.5) {
            self.inbox.extend(good);
        }
    }
}

impl Read for ScriptedPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.inbox.is_empty() {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "scripted timeout"));
        }
        let n = buf.len().min(self.inbox.len()).min(7);
        buf[..n].copy_from_slice(&self.inbox[..n]);
        self.inbox.drain(..n);
        Ok(n)
    }
}

impl Write for ScriptedPort {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.answer(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl SerialPort for ScriptedPort {
    fn name(&self) -> Option<String> {
        Some("scripted".into())
    }
    fn baud_rate(&self) -> serialport::Result<u32> {
        Ok(57_600)
    }
    fn data_bits(&self) -> serialport::Result<DataBits> {
        Ok(DataBits::Eight)
    }
    fn flow_control(&self) -> serialport::Result<FlowControl> {
        Ok(FlowControl::None)
    }
    fn parity(&self) -> serialport::Result<Parity> {
        Ok(Parity::None)
    }
    fn stop_bits(&self) -> serialport::Result<StopBits> {
        Ok(StopBits::One)
    }
    fn timeout(&self) -> Duration {
        Duration::from_millis(1)
    }
    fn set_baud_rate(&mut self, _: u32) -> serialport::Result<()> {
        Ok(())
    }
    fn set_data_bits(&mut self, _: DataBits) -> serialport::Result<()> {
        Ok(())
    }
    fn set_flow_control(&mut self, _: FlowControl) -> serialport::Result<()> {
        Ok(())
    }
    fn set_parity(&mut self, _: Parity) -> serialport::Result<()> {
        Ok(())
    }
    fn set_stop_bits(&mut self, _: StopBits) -> serialport::Result<()> {
        Ok(())
    }
    fn set_timeout(&mut self, _: Duration) -> serialport::Result<()> {
        Ok(())
    }
    fn write_request_to_send(&mut self, _: bool) -> serialport::Result<()> {
        Ok(())
    }
    fn write_data_terminal_ready(&mut self, _: bool) -> serialport::Result<()> {
        Ok(())
    }
    fn read_clear_to_send(&mut self) -> serialport::Result<bool> {
        Ok(true)
    }
    fn read_data_set_ready(&mut self) -> serialport::Result<bool> {
        Ok(true)
    }
    fn read_ring_indicator(&mut self) -> serialport::Result<bool> {
        Ok(false)
    }
    fn read_carrier_detect(&mut self) -> serialport::Result<bool> {
        Ok(true)
    }
    fn bytes_to_read(&self) -> serialport::Result<u32> {
        Ok(self.inbox.len() as u32)
    }
    fn bytes_to_write(&self) -> serialport::Result<u32> {
        Ok(0)
    }
    fn clear(&self, _: ClearBuffer) -> serialport::Result<()> {
        // `&self`: the client's explicit clear cannot empty the inbox; rustypot's flush reads.
        Ok(())
    }
    fn try_clone(&self) -> serialport::Result<Box<dyn SerialPort>> {
        Err(serialport::Error::new(
            serialport::ErrorKind::Unknown,
            "not clonable",
        ))
    }
    fn set_break(&self) -> serialport::Result<()> {
        Ok(())
    }
    fn clear_break(&self) -> serialport::Result<()> {
        Ok(())
    }
}

#[test]
fn the_client_survives_random_replies_and_recovers_on_the_next_exchange() {
    for p in [Protocol::V1, Protocol::V2] {
        let cfg = BusConfig {
            protocol: p,
            retries: 1,
            reply_timeout_ms: 2,
            ..BusConfig::default()
        };
        let port = ScriptedPort {
            protocol: p,
            rng: rng(u64::from(u8::from(p))),
            inbox: Vec::new(),
            clean: false,
        };
        let mut c = BusClient::with_port(Box::new(port), &cfg).unwrap_or_else(|e| panic!("{e}"));
        let mut faults = 0;
        for _ in 0..300 {
            // Every outcome is a value: a state or a named fault, never a panic.
            faults += usize::from(c.read_state(1).is_err());
            faults += usize::from(c.ping(2).is_err());
        }
        assert!(faults > 0, "{p:?}: the noise was never noticed");
        assert!(faults < 600, "{p:?}: no reply was ever recovered");
    }
}

#[test]
fn a_clean_exchange_after_noise_succeeds() {
    let port = ScriptedPort {
        protocol: Protocol::V1,
        rng: rng(99),
        inbox: vec![0xFF, 0xFF, 0x01, 0x40, 0x00, 0x13],
        clean: true,
    };
    let mut c = BusClient::with_port(Box::new(port), &BusConfig::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // The stale bytes are flushed before the instruction goes out.
    assert_eq!(c.read_state(1).map(|s| s.position), Ok(2048));
    assert_eq!(c.ping(1), Ok(()));
}
