//! The S1 rewards, science §4.2 Table III with the notes' sign reading.
//!
//! The paper's table says "a reward of 1 point" after each action while its description says
//! "every action returns a reward of −1"; the notes fix the reading \[I\]: every action costs 1, each
//! finger pushed past its closed limit costs 10 more, and the camera decides the terminal
//! reward, where a coin still *detected* means failure.

use temper_protocol::control::CoinEnding;

/// Every action (science §4.2 Table III, \[I\] sign): the goal is fewer movements.
pub const ACTION: f64 = -1.0;
/// Per finger pushed past its closed limit (its position stays at the limit).
pub const CLAMP: f64 = -10.0;
/// Both fingers closed and the coin still detected.
pub const CLOSED_COIN_THERE: f64 = -30.0;
/// Both fingers closed and the coin gone (picked).
pub const CLOSED_COIN_GONE: f64 = 20.0;
/// The coin gone without full closure (at the epoch limit).
pub const OPEN_COIN_GONE: f64 = 25.0;
/// The epoch limit reached with the coin still there.
pub const LIMIT_COIN_THERE: f64 = -30.0;

/// The reward of one finger action: −1, and −10 per finger it pushed past its closed limit
/// (the gripper status's `clamped` flags). science §4.2 Table III.
pub fn step_reward(clamped: [bool; 2]) -> f64 {
    ACTION + CLAMP * clamped.iter().filter(|&&c| c).count() as f64
}

/// How the terminal step ended, from the gripper (both fingers closed?) and the camera (coin
/// still detected?), with its Table III reward.
pub fn terminal(closed: bool, coin_detected: bool) -> (CoinEnding, f64) {
    let ending = match (closed, coin_detected) {
        (true, true) => CoinEnding::ClosedCoinThere,
        (true, false) => CoinEnding::ClosedCoinGone,
        (false, false) => CoinEnding::OpenCoinGone,
        (false, true) => CoinEnding::LimitCoinThere,
    };
    (ending, terminal_reward(ending))
}

/// The Table III terminal reward of an ending (0 for a skipped episode, which has no steps).
pub fn terminal_reward(ending: CoinEnding) -> f64 {
    match ending {
        CoinEnding::ClosedCoinThere => CLOSED_COIN_THERE,
        CoinEnding::ClosedCoinGone => CLOSED_COIN_GONE,
        CoinEnding::OpenCoinGone => OPEN_COIN_GONE,
        CoinEnding::LimitCoinThere => LIMIT_COIN_THERE,
        CoinEnding::Skipped => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_action_costs_one() {
        assert_eq!(step_reward([false, false]), -1.0);
    }

    #[test]
    fn each_clamped_finger_costs_ten_more() {
        assert_eq!(step_reward([true, false]), -11.0);
        assert_eq!(step_reward([false, true]), -11.0);
        assert_eq!(step_reward([true, true]), -21.0);
    }

    #[test]
    fn closed_with_the_coin_still_detected_is_minus_thirty() {
        assert_eq!(terminal(true, true), (CoinEnding::ClosedCoinThere, -30.0));
    }

    #[test]
    fn closed_with_the_coin_gone_is_plus_twenty() {
        assert_eq!(terminal(true, false), (CoinEnding::ClosedCoinGone, 20.0));
    }

    #[test]
    fn coin_gone_without_full_closure_is_plus_twenty_five() {
        assert_eq!(terminal(false, false), (CoinEnding::OpenCoinGone, 25.0));
    }

    #[test]
    fn epoch_limit_with_the_coin_there_is_minus_thirty() {
        assert_eq!(terminal(false, true), (CoinEnding::LimitCoinThere, -30.0));
    }

    #[test]
    fn a_skipped_episode_has_no_terminal_reward() {
        assert_eq!(terminal_reward(CoinEnding::Skipped), 0.0);
    }
}
