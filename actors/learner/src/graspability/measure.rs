//! A trial's outcome read from its percepts alone, never from the simulator's ground truth
//! (DESIGN "One S0 trial", steps 2, 6 and 8): the object seen on the table before, whether it
//! is still on the table after the lift, and ‖O_v‖ = ‖μ_after − μ_before‖ (science §1.6).
//!
//! An object stands on the table when its lowest point (table frame) is at most
//! `on_table_max_m` high. Displacements and "nearest" use the centroids in the camera's optical
//! frame: the camera does not move within a trial, while each frame's table fit is noisy.

use temper_graspability::TrialOutcome;
use temper_protocol::percept::{MAX_OBJECTS, ObjectSummary, PerceptOutcome, ScenePercept};

use crate::rig_error::reason_text;

/// Which frame of the trial a percept is (named in errors).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialFrame {
    /// Before the grasp (step 2).
    Before,
    /// After the lift (step 6).
    AfterLift,
    /// After the release, successes only (step 8).
    AfterRelease,
}

impl core::fmt::Display for TrialFrame {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Before => "before",
            Self::AfterLift => "after-lift",
            Self::AfterRelease => "after-release",
        })
    }
}

/// A percept that cannot be read as the trial's frame, or a frame that does not show what the
/// trial needs; the message names the frame and what it shows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasureError {
    /// Perception answered that it could not perceive the frame.
    #[error("perception failed on the {frame} frame: {reason}")]
    PerceptionFailed {
        /// Which frame.
        frame: TrialFrame,
        /// Perception's reason.
        reason: String,
    },
    /// The percept does not make sense.
    #[error("perception sent a malformed percept for the {frame} frame: {what}")]
    Malformed {
        /// Which frame.
        frame: TrialFrame,
        /// What is wrong with it.
        what: String,
    },
    /// The before frame shows no object, or more than one, on the table.
    #[error("the before frame must show exactly one object on the table, it shows {shows}")]
    NotOneObject {
        /// What the frame shows.
        shows: String,
    },
    /// The arm refused the reach, yet the object is no longer seen on the table.
    #[error("the arm refused the reach, yet the after frame shows {shows}")]
    GoneAfterRefusal {
        /// What the frame shows.
        shows: String,
    },
    /// A lifted object was not seen back on the table after its release.
    #[error(
        "the object is not on the table after the release (lifted, or out of the camera's view \
         since the lift): the after-release frame shows {shows}"
    )]
    NotReleased {
        /// What the frame shows.
        shows: String,
    },
}

/// The objects a percept carries, checked: the frame was perceived, the counts are
/// consistent and every number is finite. Past [`MAX_OBJECTS`] perception carries the largest
/// objects only; the trial is judged on those.
pub fn seen_objects(p: &ScenePercept, frame: TrialFrame) -> Result<&[ObjectSummary], MeasureError> {
    let malformed = |what: String| MeasureError::Malformed { frame, what };
    match PerceptOutcome::from_wire(p.outcome) {
        Some(PerceptOutcome::Seen) => {}
        Some(PerceptOutcome::Failed) => {
            return Err(MeasureError::PerceptionFailed {
                frame,
                reason: reason_text(&p.reason),
            });
        }
        None => return Err(malformed(format!("unknown outcome {}", p.outcome))),
    }
    let count = p.count as usize;
    if count > MAX_OBJECTS || p.objects_total < p.count {
        return Err(malformed(format!(
            "{} objects carried of {} found (at most {MAX_OBJECTS} fit)",
            p.count, p.objects_total
        )));
    }
    if p.objects_total > p.count {
        // The uncarried ones are smaller than every carried one: in practice fragments (a few
        // points of a top face), never the object itself.
        tracing::debug!(
            "the {frame} frame has {} objects; judged on the {} largest",
            p.objects_total,
            p.count
        );
    }
    let objects = &p.objects[..count];
    if let Some(i) = objects.iter().position(|o| {
        !o.centroid_camera
            .iter()
            .chain(&o.min)
            .all(|v| v.is_finite())
    }) {
        return Err(malformed(format!(
            "object {i} has a non-finite centroid or extent"
        )));
    }
    Ok(objects)
}

fn stands_on_table(o: &ObjectSummary, on_table_max_m: f64) -> bool {
    o.min[2] <= on_table_max_m
}

/// The objects of `objects` that stand on the table.
pub fn on_table(
    objects: &[ObjectSummary],
    on_table_max_m: f64,
) -> impl Iterator<Item = &ObjectSummary> {
    objects
        .iter()
        .filter(move |o| stands_on_table(o, on_table_max_m))
}

fn distance_m(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The on-table object of `objects` nearest to `to` (camera frame), if any stands there.
pub fn nearest_on_table<'a>(
    objects: &'a [ObjectSummary],
    on_table_max_m: f64,
    to: &[f64; 3],
) -> Option<&'a ObjectSummary> {
    on_table(objects, on_table_max_m).min_by(|a, b| {
        distance_m(&a.centroid_camera, to).total_cmp(&distance_m(&b.centroid_camera, to))
    })
}

/// What a (validated) frame showed, for an error: how many objects on and above the table,
/// the height of each one's lowest point, and how many smaller ones were not carried.
fn describe(p: &ScenePercept, on_table_max_m: f64) -> String {
    let objects = p.objects.get(..p.count as usize).unwrap_or(&[]);
    let on = on_table(objects, on_table_max_m).count();
    let bottoms: Vec<String> = objects.iter().map(|o| format!("{:.3}", o.min[2])).collect();
    let uncarried = p.objects_total.saturating_sub(p.count);
    let more = if uncarried > 0 {
        format!(", and {uncarried} smaller one(s) not carried")
    } else {
        String::new()
    };
    format!(
        "{on} object(s) on the table and {} above it (lowest points at z = [{}] m, on the table \
         up to {on_table_max_m} m){more}",
        objects.len() - on,
        bottoms.join(", ")
    )
}

/// What the after-lift frame says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AfterLift {
    /// An object is still on the table: a failed trial, ‖O_v‖ measured.
    Failed(TrialOutcome),
    /// Nothing is on the table any more: lifted; ‖O_v‖ comes from the after-release frame.
    Lifted,
}

/// One trial's measurement, begun from its before frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialMeasure {
    /// μ_before, camera frame, m.
    before: [f64; 3],
    on_table_max_m: f64,
}

impl TrialMeasure {
    /// Begins with the before frame, which must show exactly one object on the table.
    pub fn before(p: &ScenePercept, on_table_max_m: f64) -> Result<Self, MeasureError> {
        let objects = seen_objects(p, TrialFrame::Before)?;
        let mut standing = on_table(objects, on_table_max_m);
        match (standing.next(), standing.next()) {
            (Some(o), None) => Ok(Self {
                before: o.centroid_camera,
                on_table_max_m,
            }),
            _ => Err(MeasureError::NotOneObject {
                shows: describe(p, on_table_max_m),
            }),
        }
    }

    /// μ_before, camera frame, m.
    pub fn before_centroid(&self) -> [f64; 3] {
        self.before
    }

    fn displacement(
        &self,
        p: &ScenePercept,
        frame: TrialFrame,
    ) -> Result<Option<f64>, MeasureError> {
        let objects = seen_objects(p, frame)?;
        Ok(nearest_on_table(objects, self.on_table_max_m, &self.before)
            // science §1.6: ‖O_v‖ in cm.
            .map(|o| 100.0 * distance_m(&o.centroid_camera, &self.before)))
    }

    /// Reads the after-lift frame: success is no object on the table any more (every seen
    /// object's lowest point above `on_table_max_m`); else a failure whose ‖O_v‖ is taken to
    /// the on-table object nearest μ_before.
    pub fn after_lift(&self, p: &ScenePercept) -> Result<AfterLift, MeasureError> {
        Ok(match self.displacement(p, TrialFrame::AfterLift)? {
            Some(ov_cm) => AfterLift::Failed(TrialOutcome {
                success: false,
                ov_cm,
            }),
            None => AfterLift::Lifted,
        })
    }

    /// Reads the after frame of a trial whose Reach the arm refused: a failure (nothing was
    /// grasped) whose ‖O_v‖ is still measured; the object must still be seen on the table.
    pub fn after_refusal(&self, p: &ScenePercept) -> Result<TrialOutcome, MeasureError> {
        match self.displacement(p, TrialFrame::AfterLift)? {
            Some(ov_cm) => Ok(TrialOutcome {
                success: false,
                ov_cm,
            }),
            None => Err(MeasureError::GoneAfterRefusal {
                shows: describe(p, self.on_table_max_m),
            }),
        }
    }

    /// Reads the after-release frame of a lifted object: a success whose ‖O_v‖ is taken to the
    /// on-table object nearest μ_before; the released object must be seen on the table.
    pub fn after_release(&self, p: &ScenePercept) -> Result<TrialOutcome, MeasureError> {
        match self.displacement(p, TrialFrame::AfterRelease)? {
            Some(ov_cm) => Ok(TrialOutcome {
                success: true,
                ov_cm,
            }),
            None => Err(MeasureError::NotReleased {
                shows: describe(p, self.on_table_max_m),
            }),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
