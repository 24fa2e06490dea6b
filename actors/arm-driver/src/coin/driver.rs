//! One arm goal in, one arm status out: plan, check, move, report.

use temper_protocol::Reason;
use temper_protocol::arm::{ArmGoal, ArmOutcome, ArmStatus};

use crate::backend::BackendFault;
use crate::coin::backend::ArmBackend;
use crate::coin::planner::Planner;

/// Position reported while the driver does not know where the tool is (before the first
/// motion, and after a failed one).
pub const UNKNOWN_POSITION: [f32; 3] = [f32::NAN; 3];

/// Serves arm goals on a backend: refuses bad goals without moving, moves good ones.
pub struct Driver<B> {
    planner: Planner,
    backend: B,
    tolerance_m: f32,
    position: [f32; 3],
}

impl<B: ArmBackend> Driver<B> {
    /// A driver planning with `planner` and moving `backend`; a motion that ends more than
    /// `tolerance_m` from its goal is a fault.
    pub fn new(planner: Planner, backend: B, tolerance_m: f32) -> Self {
        Self {
            planner,
            backend,
            tolerance_m,
            position: UNKNOWN_POSITION,
        }
    }

    /// The last known tool position, m ([`UNKNOWN_POSITION`] when unknown).
    pub fn position(&self) -> [f32; 3] {
        self.position
    }

    /// The backend.
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The backend, to drive it directly.
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// Serves one goal. A goal outside the envelope or with an unknown motion is refused
    /// (nothing moves); a backend failure is a fault. The status echoes the goal's header.
    pub fn handle(&mut self, goal: &ArmGoal) -> ArmStatus {
        let h = goal.header;
        let _span = tracing::debug_span!("arm_goal", trace = h.trace_id, seq = h.seq).entered();
        let mut status = ArmStatus {
            header: h.reply(),
            outcome: ArmOutcome::Reached as u32,
            position_m: self.position,
            reason: Reason::EMPTY,
        };
        let target = match self.planner.plan_wire(goal.motion, goal.target_mm) {
            Ok(t) => t,
            Err(e) => {
                // Refusing is the envelope doing its job; the reason goes back to the requester.
                tracing::info!("arm goal {} refused: {e}", h.seq);
                status.outcome = ArmOutcome::Refused as u32;
                status.reason = Reason::new(&e.to_string());
                return status;
            }
        };
        self.backend.set_trace(h.trace_id);
        match self
            .backend
            .move_to(&target)
            .and_then(|p| self.verify(target.position_m, p))
        {
            Ok(p) => {
                tracing::debug!("arm reached {p:?}");
                self.position = p;
            }
            Err(f) => {
                tracing::warn!("arm goal {} faulted: {f}", h.seq);
                self.position = match f {
                    BackendFault::MissedGoal { reached, .. } => reached,
                    _ => UNKNOWN_POSITION,
                };
                status.outcome = ArmOutcome::Fault as u32;
                status.reason = Reason::new(&f.to_string());
            }
        }
        status.position_m = self.position;
        status
    }

    fn verify(&self, goal: [f32; 3], reached: [f32; 3]) -> Result<[f32; 3], BackendFault> {
        if reached.iter().any(|v| !v.is_finite()) {
            return Err(BackendFault::BadPosition(reached));
        }
        let miss = goal
            .iter()
            .zip(reached)
            .map(|(g, r)| f64::from(g - r).powi(2))
            .sum::<f64>()
            .sqrt();
        if miss > f64::from(self.tolerance_m) {
            return Err(BackendFault::MissedGoal {
                goal,
                reached,
                miss_mm: (miss * 1000.0) as f32,
            });
        }
        Ok(reached)
    }
}

#[cfg(test)]
mod tests {
    use temper_protocol::Header;
    use temper_protocol::arm::ArmMotion;

    use super::*;
    use crate::coin::backend::ToolGoal;

    /// Records every move; answers with the goal (plus an offset), or fails when told to.
    #[derive(Default)]
    struct FakeArm {
        moves: Vec<[f32; 3]>,
        offset: f32,
        fail: Option<BackendFault>,
        trace: u64,
    }

    impl ArmBackend for FakeArm {
        fn move_to(&mut self, g: &ToolGoal) -> Result<[f32; 3], BackendFault> {
            let t = g.position_m;
            self.moves.push(t);
            match &self.fail {
                Some(f) => Err(f.clone()),
                None => Ok([t[0] + self.offset, t[1], t[2]]),
            }
        }
        fn set_trace(&mut self, trace_id: u64) {
            self.trace = trace_id;
        }
    }

    fn goal(seq: u64, motion: u32, target_mm: [f32; 2]) -> ArmGoal {
        ArmGoal {
            header: Header::new(seq, 40 + seq),
            motion,
            target_mm,
        }
    }

    fn outcome(s: &ArmStatus) -> Option<ArmOutcome> {
        ArmOutcome::from_wire(s.outcome)
    }

    fn near(a: [f32; 3], b: [f32; 3]) {
        assert!(
            a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6),
            "{a:?} vs {b:?}"
        );
    }

    fn driver(arm: FakeArm) -> Driver<FakeArm> {
        Driver::new(Planner::default(), arm, 0.005)
    }

    #[test]
    fn reaches_good_goals_and_refuses_bad_ones_without_moving() {
        let mut d = driver(FakeArm::default());
        assert!(d.position().iter().all(|v| v.is_nan()));

        let s = d.handle(&goal(1, ArmMotion::OverTarget as u32, [412.0, 100.0]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
        assert_eq!(
            s.reason.as_str(),
            "goal (0.912, 0.100, 0.020) m is outside the arm envelope: x 0.912 > max 0.750"
        );
        assert_eq!((s.header.seq, s.header.trace_id), (1, 41));
        assert!(d.backend().moves.is_empty());

        let s = d.handle(&goal(2, 9, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
        assert!(s.reason.as_str().contains("unknown arm motion 9"));
        let s = d.handle(&goal(3, ArmMotion::OverTarget as u32, [f32::NAN, 0.0]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
        assert!(d.backend().moves.is_empty());

        // Still serving after the refusals.
        let s = d.handle(&goal(4, ArmMotion::OverTarget as u32, [0.0, 0.0]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached));
        // Where the IRB 140's axes put the tool: the goal, to f32 (y within 1e-17 of 0).
        near(s.position_m, [0.5, 0.0, 0.02]);
        assert!(s.reason.is_empty());
        assert_eq!(d.backend().trace, 44);
        let s = d.handle(&goal(5, ArmMotion::Home as u32, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached));
        near(s.position_m, [0.35, 0.0, 0.5]);
        let home = s.position_m;
        // A refusal reports the last known position.
        let s = d.handle(&goal(6, ArmMotion::OverTarget as u32, [0.0, 600.0]));
        assert_eq!(
            (outcome(&s), s.position_m),
            (Some(ArmOutcome::Refused), home)
        );
        assert_eq!(d.backend().moves.len(), 2);
        near(d.backend().moves[0], [0.5, 0.0, 0.02]);
        near(d.backend().moves[1], [0.35, 0.0, 0.5]);
    }

    #[test]
    fn a_backend_failure_is_a_fault_with_its_reason() {
        let mut d = driver(FakeArm {
            fail: Some(BackendFault::NoReply {
                waited: std::time::Duration::from_secs(10),
            }),
            ..FakeArm::default()
        });
        let s = d.handle(&goal(1, ArmMotion::Away as u32, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Fault));
        assert_eq!(s.reason.as_str(), "the arm did not report back within 10s");
        assert!(s.position_m.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn stopping_short_of_the_goal_is_a_fault() {
        let mut d = driver(FakeArm {
            offset: 0.02,
            ..FakeArm::default()
        });
        let s = d.handle(&goal(1, ArmMotion::Home as u32, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Fault));
        assert!(
            s.reason.as_str().contains("20.0 mm from the goal"),
            "{:?}",
            s.reason
        );
        assert!((s.position_m[0] - 0.37).abs() < 1e-6);
    }

    #[test]
    fn a_goal_the_irb_140_cannot_reach_with_the_tool_down_is_refused_without_moving() {
        let mut d = driver(FakeArm::default());
        // Inside the envelope's box, high and near the base: axis 5 would pass 115°.
        let mut p = Planner::default();
        p.poses.home_m = [0.15, -0.375, 0.7];
        let mut d2 = Driver::new(p, FakeArm::default(), 0.005);
        let s = d2.handle(&goal(1, ArmMotion::Home as u32, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
        assert!(
            s.reason
                .as_str()
                .contains("out of the IRB 140's reach with the tool down"),
            "{:?}",
            s.reason
        );
        assert!(d2.backend().moves.is_empty());
        let s = d.handle(&goal(1, ArmMotion::Home as u32, [0.0; 2]));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached));
    }
}
