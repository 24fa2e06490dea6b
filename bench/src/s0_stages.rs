//! Where an S0 trial's time goes, from timestamps alone (pure; [`crate::s0`] feeds it).
//!
//! The trial's timeline, from its first request sent to its last reply read, is cut at every
//! timestamp: the learner's clock when it sends a request and when it has read the reply, and
//! the header stamps of the replies (and of the depth frame, which the camera stamps when it
//! sends it). Each piece goes to one stage, so the stages add up to the trial:
//! - request sent → reply stamped: the device's stage (scene, arm, gripper); for a frame,
//!   sent → frame stamped is the camera's and frame stamped → percept stamped perception's;
//! - reply stamped → reply read, and reply read → next request sent: the learner's.
//!
//! All clocks are `CLOCK_MONOTONIC` on one host, so stamps of different processes compare.

/// One S0 trial, or where its time went: each stage is the sum over the trial's requests of
/// the interval named, from the learner's clock and the replies' header stamps
/// (`CLOCK_MONOTONIC`, comparable between processes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum S0Stage {
    /// The whole trial, first request sent to last reply read.
    Trial,
    /// Simulator: `ObjectReset` sent → `SceneReady` stamped.
    Scene,
    /// Arm driver (and its sim links): `S0ArmGoal` sent → `S0ArmStatus` stamped.
    Arm,
    /// Gripper driver (and its servo bus): `GripperCommand` sent → `GripperStatus` stamped.
    Gripper,
    /// Camera (world state and render): `FrameRequest` sent → depth frame stamped.
    Frame,
    /// Perception: depth frame stamped → `ScenePercept` stamped.
    Perception,
    /// The learner: reply stamped → reply read (the wake-ups back), and its own work between
    /// a reply and the next request.
    Learner,
}

impl S0Stage {
    /// Every stage, the trial first.
    pub const ALL: [Self; 7] = [
        Self::Trial,
        Self::Scene,
        Self::Arm,
        Self::Gripper,
        Self::Frame,
        Self::Perception,
        Self::Learner,
    ];

    /// The stage's name in tables.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Trial => "whole trial",
            Self::Scene => "scene (simulator)",
            Self::Arm => "arm",
            Self::Gripper => "gripper",
            Self::Frame => "frame (camera)",
            Self::Perception => "perception",
            Self::Learner => "learner (replies back + own work)",
        }
    }
}

/// One trial's stage sums, ns (the trial's own: [`S0Stage::Trial`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StageClock {
    sums: [u64; S0Stage::ALL.len()],
    first_sent: Option<u64>,
    last_read: Option<u64>,
}

fn slot(stage: S0Stage) -> usize {
    S0Stage::ALL.iter().position(|s| *s == stage).unwrap_or(0)
}

impl StageClock {
    fn add(&mut self, stage: S0Stage, from: u64, to: u64) {
        // A clock read out of order (never expected on one host) counts as nothing.
        self.sums[slot(stage)] += to.saturating_sub(from);
    }

    /// A request is sent at `sent`: the time since the last reply was read is the learner's.
    pub fn sent(&mut self, sent: u64) {
        if let Some(read) = self.last_read {
            self.add(S0Stage::Learner, read, sent);
        }
        self.first_sent.get_or_insert(sent);
    }

    /// The reply to the request sent at `sent` was stamped by `stage`'s device at `stamp` and
    /// read at `read`.
    pub fn replied(&mut self, stage: S0Stage, sent: u64, stamp: u64, read: u64) {
        self.add(stage, sent, stamp);
        self.add(S0Stage::Learner, stamp, read);
        self.last_read = Some(read);
    }

    /// The frame requested at `sent` was stamped by the camera at `frame`, its percept by
    /// perception at `percept`, and the percept read at `read`.
    pub fn perceived(&mut self, sent: u64, frame: u64, percept: u64, read: u64) {
        self.add(S0Stage::Frame, sent, frame);
        self.add(S0Stage::Perception, frame, percept);
        self.add(S0Stage::Learner, percept, read);
        self.last_read = Some(read);
    }

    /// The stage's sum, ns; the trial's is first sent → last read.
    pub fn get(&self, stage: S0Stage) -> u64 {
        match stage {
            S0Stage::Trial => match (self.first_sent, self.last_read) {
                (Some(a), Some(b)) => b.saturating_sub(a),
                _ => 0,
            },
            s => self.sums[slot(s)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stages_partition_the_trial() {
        let mut c = StageClock::default();
        c.sent(100);
        c.replied(S0Stage::Scene, 100, 130, 135);
        c.sent(140);
        c.perceived(140, 1140, 3140, 3150);
        c.sent(3160);
        c.replied(S0Stage::Arm, 3160, 3260, 3262);
        c.sent(3262);
        c.replied(S0Stage::Gripper, 3262, 3300, 3310);
        assert_eq!(c.get(S0Stage::Trial), 3210);
        assert_eq!(c.get(S0Stage::Scene), 30);
        assert_eq!(c.get(S0Stage::Frame), 1000);
        assert_eq!(c.get(S0Stage::Perception), 2000);
        assert_eq!(c.get(S0Stage::Arm), 100);
        assert_eq!(c.get(S0Stage::Gripper), 38);
        // 5 + 5 (between calls) + 10 + 10 + 2 + 0 + 10.
        assert_eq!(c.get(S0Stage::Learner), 42);
        let parts: u64 = S0Stage::ALL[1..].iter().map(|s| c.get(*s)).sum();
        assert_eq!(parts, c.get(S0Stage::Trial));
    }

    #[test]
    fn an_empty_trial_and_out_of_order_clocks_count_nothing() {
        let mut c = StageClock::default();
        assert_eq!(c.get(S0Stage::Trial), 0);
        c.sent(500);
        c.replied(S0Stage::Arm, 500, 400, 450);
        assert_eq!(c.get(S0Stage::Arm), 0);
        assert_eq!(c.get(S0Stage::Learner), 50);
    }
}
