//! Tests of the coin world, driven the way the gripper driver drives the bus.

use std::time::Duration;

use temper_protocol::gripper::FingerAction;
use temper_protocol::smart_camera::Reading;

use super::*;
use crate::coin::{STEPS, WorldConfig};

/// The gripper driver's rule, restated: a moved finger goes one grid step closed unless it is
/// closed (i = 24 or load ≥ close load); the other holds its position.
fn step(w: &mut World, action: FingerAction) -> Motion {
    let moves = action.moves();
    let mut goals = [None; 2];
    for (k, goal) in goals.iter_mut().enumerate() {
        let f = *w.finger(k);
        let closed = f.index() == STEPS || w.load(k) >= f.limits.close_load;
        *goal = Some(if moves[k] && !closed {
            f.position_of(f.index() + 1)
        } else {
            f.position
        });
    }
    w.write_goals(goals)
}

fn closed(w: &World, k: usize) -> bool {
    let f = w.finger(k);
    f.index() == STEPS || w.load(k) >= f.limits.close_load
}

fn over_coin(w: &World, cfg: &WorldConfig, height_m: f64) -> [f64; 3] {
    let o = cfg.arm.camera_origin_m;
    let c = w.coin();
    [
        o[0] + c.x_mm / 1000.0,
        o[1] + c.y_mm / 1000.0,
        o[2] + height_m,
    ]
}

/// One S1 episode: reset, tool over the coin, `policy` until both fingers close (≤ 50 actions).
fn episode(seed: u64, policy: impl Fn(&World) -> FingerAction) -> World {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    w.reset(seed);
    let target = over_coin(&w, &cfg, 0.05);
    w.move_tool(target).expect("finite target");
    for _ in 0..50 {
        if closed(&w, 0) && closed(&w, 1) {
            break;
        }
        let a = policy(&w);
        step(&mut w, a);
    }
    w
}

fn synchronous(_: &World) -> FingerAction {
    FingerAction::CloseBoth
}

/// Finger 1 first as far as it goes, then finger 2.
fn finger1_first(w: &World) -> FingerAction {
    if closed(w, 0) {
        FingerAction::CloseFinger2
    } else {
        FingerAction::CloseFinger1
    }
}

fn picked(w: &World) -> bool {
    w.extraction().is_some_and(|e| e.picked)
}

#[test]
fn same_seed_and_actions_give_the_same_episode() {
    let actions = |w: &World| match w.finger(0).index() % 3 {
        0 => FingerAction::CloseBoth,
        1 => FingerAction::CloseFinger2,
        _ => FingerAction::CloseFinger1,
    };
    for seed in [1, 42, 9_999_999] {
        let a = episode(seed, actions);
        let b = episode(seed, actions);
        assert_eq!(a.coin(), b.coin());
        assert_eq!(a.extraction(), b.extraction());
        assert_eq!(a.finger(0), b.finger(0));
        assert_eq!(a.finger(1), b.finger(1));
        assert_eq!(a.sim_time_ns(), b.sim_time_ns());
        assert_eq!(a.camera_reading(), b.camera_reading());
    }
    assert_ne!(episode(1, actions).coin(), episode(2, actions).coin());
    // A reset replays the seed exactly, whatever happened before.
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    w.reset(7);
    let first = *w.coin();
    step(&mut w, FingerAction::CloseBoth);
    w.reset(7);
    assert_eq!(*w.coin(), first);
    assert_eq!(w.finger(0).position, 2000);
}

#[test]
fn synchronous_closing_picks_far_more_often_than_asynchronous() {
    let seeds = 0..200u64;
    let sync = seeds
        .clone()
        .filter(|s| picked(&episode(*s, synchronous)))
        .count();
    let asyn = seeds
        .filter(|s| picked(&episode(*s, finger1_first)))
        .count();
    eprintln!("picked: synchronous {sync}/200, finger 1 first {asyn}/200");
    assert!(sync >= 160, "synchronous picked {sync}/200");
    assert!(asyn <= 60, "asynchronous picked {asyn}/200");
    // Every episode made its one attempt.
    let w = episode(3, synchronous);
    let e = w.extraction().expect("an attempt");
    assert_eq!(e.asynchrony, 0);
    assert!((e.probability - 0.9).abs() < 1e-12);
}

#[test]
fn a_picked_coin_is_gone_until_the_next_reset() {
    let seed = (0..50u64)
        .find(|s| picked(&episode(*s, synchronous)))
        .expect("some seed picks");
    let mut w = episode(seed, synchronous);
    assert_eq!(w.coin().place, CoinPlace::Held);
    w.move_tool([0.5, 0.4, 0.6]).expect("finite target");
    assert_eq!(w.camera_reading(), Reading::NoCoin);
    w.write_goals([Some(2000), Some(1850)]);
    assert_eq!(w.camera_reading(), Reading::NoCoin);
    w.reset(seed + 1000);
    assert!(matches!(w.camera_reading(), Reading::Coin { .. }));
}

#[test]
fn goals_are_clamped_to_the_travel_and_the_limit_loads_the_finger() {
    let mut cfg = WorldConfig::default();
    cfg.coin.require_tool_over_coin = true;
    let mut w = World::new(&cfg); // tool high above the table: no contact
    w.write_goals([Some(0), Some(4000)]);
    assert_eq!(w.finger(0).position, 800);
    assert_eq!(w.finger(1).position, 1850);
    assert_eq!(w.load(0), 140);
    assert_eq!(w.load(1), 0);
    assert_eq!(w.extraction(), None);
    // At the limit, the driver's rule stops moving it.
    let before = w.finger(0).position;
    let m = step(&mut w, FingerAction::CloseFinger1);
    assert_eq!(w.finger(0).position, before);
    assert_eq!(m.duration, Duration::ZERO);
}

#[test]
fn a_finger_far_ahead_is_blocked_at_the_coin_until_the_other_catches_up() {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    w.reset(11);
    let target = over_coin(&w, &cfg, 0.05);
    w.move_tool(target).expect("finite target");
    let ic = w.coin().contact_index;
    let lead = cfg.coin.block_lead;
    for _ in 0..24 {
        step(&mut w, FingerAction::CloseFinger1);
    }
    assert_eq!(w.finger(0).index(), ic, "finger 1 stops at the coin");
    assert!(w.finger(0).blocked);
    assert_eq!(w.load(0), 140 + 20);
    assert!(closed(&w, 0) && !closed(&w, 1));
    // Finger 2 closes: finger 1 stays pressed until finger 2 is within the lead.
    while i32::from(ic) - i32::from(w.finger(1).index()) > i32::from(lead) + 1 {
        step(&mut w, FingerAction::CloseFinger2);
        assert!(w.finger(0).blocked);
    }
    step(&mut w, FingerAction::CloseFinger2);
    assert_eq!(w.finger(1).index(), ic - lead);
    assert!(!w.finger(0).blocked);
    assert_eq!(w.load(0), 0);
    assert_eq!(w.finger(0).index(), ic);
    assert_eq!(w.extraction(), None);
    // Finger 1 is free again and now passes the rim; finger 2 then makes the attempt.
    step(&mut w, FingerAction::CloseFinger1);
    assert_eq!(w.finger(0).index(), ic + 1);
    while w.extraction().is_none() {
        step(&mut w, FingerAction::CloseFinger2);
    }
    // A is the largest lag of the episode: finger 2 still open while finger 1 pressed.
    assert_eq!(w.extraction().map(|e| e.asynchrony), Some(ic));
}

#[test]
fn fingers_close_on_air_when_the_tool_is_not_over_the_coin() {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    w.reset(5);
    for _ in 0..24 {
        step(&mut w, FingerAction::CloseBoth);
    }
    assert_eq!(w.finger(0).index(), 24);
    assert_eq!(w.extraction(), None);
    // Arriving with closed fingers does not lever the coin either.
    let target = over_coin(&w, &cfg, 0.05);
    w.move_tool(target).expect("finite target");
    step(&mut w, FingerAction::CloseBoth);
    assert_eq!(w.extraction(), None);
    assert_eq!(w.coin().place, CoinPlace::OnTable);
}

#[test]
fn the_tool_hides_the_coin_only_when_low_and_near() {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    w.reset(21);
    let coin = *w.coin();
    assert!(matches!(w.camera_reading(), Reading::Coin { .. }));
    let low = over_coin(&w, &cfg, 0.1);
    w.move_tool(low).expect("finite target");
    assert!(w.coin_occluded());
    assert_eq!(w.camera_reading(), Reading::NoCoin);
    let high = over_coin(&w, &cfg, 0.35);
    w.move_tool(high).expect("finite target");
    assert!(!w.coin_occluded());
    let aside = [low[0] + 0.081, low[1], low[2]];
    w.move_tool(aside).expect("finite target");
    assert!(!w.coin_occluded());
    match w.camera_reading() {
        Reading::Coin {
            x_mm,
            y_mm,
            diameter_mm,
        } => {
            assert_eq!(x_mm, coin.x_mm as f32);
            assert_eq!(y_mm, coin.y_mm as f32);
            assert_eq!(diameter_mm, coin.diameter_mm as f32);
        }
        Reading::NoCoin => panic!("the coin is visible"),
    }
    assert!(w.move_tool([f64::NAN, 0.0, 0.0]).is_err());
}

#[test]
fn simulated_time_follows_the_largest_move() {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    let m = step(&mut w, FingerAction::CloseBoth);
    assert_eq!(m.duration, Duration::from_millis(210));
    let m = w.write_goals([Some(1850), None]); // finger 1 two steps further
    assert_eq!(m.duration, Duration::from_millis(420));
    let m = w.write_goals([Some(2000), Some(1850)]); // open: 3 steps for finger 1
    assert_eq!(m.duration, Duration::from_millis(630));
    assert_eq!(w.sim_time_ns(), 1_260_000_000);
    let from = w.tool_m();
    let m = w
        .move_tool([from[0] + 0.3, from[1] - 0.4, from[2]])
        .expect("finite target");
    assert!((m.duration.as_secs_f64() - 1.0).abs() < 1e-9);
    // A full close, one step at a time: 24 × 0.21 s (science §4.5: 24 actions ≈ 5 s).
    let mut w = World::new(&cfg);
    let total: Duration = (0..24)
        .map(|_| step(&mut w, FingerAction::CloseBoth).duration)
        .sum();
    assert_eq!(total, Duration::from_millis(24 * 210));
}

#[test]
fn diameters_and_positions_stay_in_their_ranges() {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for seed in 0..1000 {
        w.reset(seed);
        let c = w.coin();
        assert!((25.2..=31.9).contains(&c.diameter_mm), "{c:?}");
        assert!(c.x_mm.abs() <= 60.0 && c.y_mm.abs() <= 60.0, "{c:?}");
        lo = lo.min(c.diameter_mm);
        hi = hi.max(c.diameter_mm);
    }
    assert!(lo < 25.5 && hi > 31.6, "the range is covered: {lo}..{hi}");
}
