//! Turning a smart-camera read into the [`CoinDetection`] reply.

use temper_protocol::camera::{CoinDetection, CoinOutcome};
use temper_protocol::smart_camera::Reading;
use temper_protocol::{Header, Reason};

use super::link::NoAnswer;

/// The reply to the request with header `request`: Coin / NoCoin / NoAnswer (with the reason),
/// always carrying the camera's count of rejected datagrams.
pub fn detection(
    request: &Header,
    answer: &Result<Reading, NoAnswer>,
    malformed: u64,
) -> CoinDetection {
    let mut d = CoinDetection {
        header: request.reply(),
        outcome: CoinOutcome::NoAnswer as u32,
        position_mm: [0.0; 2],
        diameter_mm: 0.0,
        malformed_datagrams: malformed,
        reason: Reason::EMPTY,
    };
    match answer {
        Ok(Reading::Coin {
            x_mm,
            y_mm,
            diameter_mm,
        }) => {
            d.outcome = CoinOutcome::Coin as u32;
            d.position_mm = [*x_mm, *y_mm];
            d.diameter_mm = *diameter_mm;
        }
        Ok(Reading::NoCoin) => d.outcome = CoinOutcome::NoCoin as u32,
        Err(e) => d.reason = Reason::new(&e.to_string()),
    }
    d
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    #[test]
    fn maps_every_answer_and_echoes_the_request() {
        let h = Header {
            seq: 9,
            stamp_ns: 123,
            trace_id: 77,
            sent: 1,
        };
        let coin = Reading::Coin {
            x_mm: 10.0,
            y_mm: -5.0,
            diameter_mm: 28.5,
        };
        let d = detection(&h, &Ok(coin), 4);
        assert_eq!((d.header.seq, d.header.trace_id), (9, 77));
        assert_eq!(CoinOutcome::from_wire(d.outcome), Some(CoinOutcome::Coin));
        assert_eq!((d.position_mm, d.diameter_mm), ([10.0, -5.0], 28.5));
        assert_eq!(d.malformed_datagrams, 4);
        assert!(d.reason.is_empty());

        let d = detection(&h, &Ok(Reading::NoCoin), 0);
        assert_eq!(CoinOutcome::from_wire(d.outcome), Some(CoinOutcome::NoCoin));

        let timeout = NoAnswer::TriggerTimeout {
            waited: Duration::from_secs(3),
            trigger: "127.0.0.1:7001".parse().unwrap(),
        };
        let d = detection(&h, &Err(timeout), 12);
        assert_eq!(
            CoinOutcome::from_wire(d.outcome),
            Some(CoinOutcome::NoAnswer)
        );
        assert_eq!(d.malformed_datagrams, 12);
        assert_eq!(
            d.reason.as_str(),
            "no valid smart-camera datagram within 3s of the trigger to 127.0.0.1:7001"
        );
        let passive = detection(
            &h,
            &Err(NoAnswer::CycleTimeout {
                waited: Duration::from_millis(2500),
            }),
            0,
        );
        assert!(
            passive.reason.as_str().contains("2.5s"),
            "{:?}",
            passive.reason
        );
    }
}
