//! The S0 rig's world model, shared by the simulator, the camera's sim source, perception
//! tests, grasp planning and the arm driver (the one sharing DESIGN.md allows): the table, the
//! three objects, the gripper and the camera. Plain numbers, no geometry library.
//!
//! Frames: the **world frame** is the table frame: z up, the table top at z = 0, the arm's base
//! at the origin. The camera's optical frame follows PCL/ROS: z forward, x right, y down.
//! Lengths in m, masses in kg.

/// The three objects of S0 (science §3.10).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectKind {
    /// A ~5 cm plastic block.
    Cube,
    /// A toy bowling pin: tall, light, small base.
    Pin,
    /// A hard, light ball, larger than the gripper can hold.
    Ball,
}

impl ObjectKind {
    /// All objects, in the paper's order.
    pub const ALL: [ObjectKind; 3] = [Self::Cube, Self::Pin, Self::Ball];

    /// The object's physical description.
    pub fn spec(self) -> &'static ObjectSpec {
        match self {
            Self::Cube => &CUBE,
            Self::Pin => &PIN,
            Self::Ball => &BALL,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cube => "cube",
            Self::Pin => "pin",
            Self::Ball => "ball",
        }
    }
}

/// An object's shape, resting on the table with its axis vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// A box with these half extents (x, y, z).
    Box {
        /// Half extents, m.
        half: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A solid of revolution about z: (height above its base, radius) pairs, bottom to top.
    Lathe {
        /// The profile, m; heights increase strictly, radii are positive.
        profile: &'static [(f64, f64)],
    },
}

/// What the physics needs of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSpec {
    /// Which object.
    pub kind: ObjectKind,
    /// Its shape.
    pub shape: ObjectShape,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Coulomb friction coefficient against the gripper's finger pads.
    pub friction: f64,
    /// Height of its centre of mass above its base, m.
    pub com_height_m: f64,
}

impl ObjectSpec {
    /// Total height, m.
    pub fn height(&self) -> f64 {
        match self.shape {
            ObjectShape::Box { half } => 2.0 * half[2],
            ObjectShape::Sphere { radius } => 2.0 * radius,
            ObjectShape::Lathe { profile } => profile.last().map_or(0.0, |p| p.0),
        }
    }
}

/// The cube: a 5 cm ABS block, 60 g; μ 0.8 against the rubber finger pads.
pub const CUBE: ObjectSpec = ObjectSpec {
    kind: ObjectKind::Cube,
    shape: ObjectShape::Box {
        half: [0.025, 0.025, 0.025],
    },
    mass_kg: 0.060,
    friction: 0.8,
    com_height_m: 0.025,
};

/// The bowling pin profile: small base, a belly, a thin neck, a head.
pub const PIN_PROFILE: &[(f64, f64)] = &[
    (0.0, 0.011),
    (0.010, 0.015),
    (0.035, 0.021),
    (0.060, 0.016),
    (0.080, 0.009),
    (0.095, 0.012),
    (0.108, 0.011),
    (0.120, 0.004),
];

/// The bowling pin: 12 cm tall, 35 g, base Ø 2.2 cm.
pub const PIN: ObjectSpec = ObjectSpec {
    kind: ObjectKind::Pin,
    shape: ObjectShape::Lathe {
        profile: PIN_PROFILE,
    },
    mass_kg: 0.035,
    friction: 0.5,
    com_height_m: 0.045,
};

/// The ball: Ø 8 cm hard plastic, 45 g, smooth.
pub const BALL: ObjectSpec = ObjectSpec {
    kind: ObjectKind::Ball,
    shape: ObjectShape::Sphere { radius: 0.040 },
    mass_kg: 0.045,
    friction: 0.25,
    com_height_m: 0.040,
};

// science §3.10: the ball is larger than the gripper can hold across its middle.
const _: () = match BALL.shape {
    ObjectShape::Sphere { radius } => assert!(2.0 * radius > GRIPPER.max_aperture_m),
    _ => panic!("the ball is a sphere"),
};

/// Where an object is presented: on the table in front of the arm, m (world x, y).
pub const PRESENT_AT: [f64; 2] = [0.30, 0.0];

/// The Cyton Veta's parallel two-finger gripper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperSpec {
    /// Widest opening between the finger pads, m.
    pub max_aperture_m: f64,
    /// Finger pad width (across the closing line), m.
    pub finger_width_m: f64,
    /// Finger thickness (along the closing line), m.
    pub finger_thickness_m: f64,
    /// Finger length (from the palm to the tip), m.
    pub finger_length_m: f64,
}

/// \[I\] The gripper of science §5.3 (the Cyton's own gripper; dimensions are our reading).
pub const GRIPPER: GripperSpec = GripperSpec {
    max_aperture_m: 0.065,
    finger_width_m: 0.018,
    finger_thickness_m: 0.008,
    finger_length_m: 0.045,
};

/// A depth camera's intrinsics and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Focal length x, px.
    pub fx: f64,
    /// Focal length y, px.
    pub fy: f64,
    /// Principal point x, px.
    pub cx: f64,
    /// Principal point y, px.
    pub cy: f64,
    /// Nearest valid depth, m.
    pub min_range_m: f64,
    /// Farthest valid depth, m.
    pub max_range_m: f64,
}

/// science §1.8: the ASUS Xtion Pro Live at VGA.
pub const XTION: Intrinsics = Intrinsics {
    width: 640,
    height: 480,
    fx: 575.8157,
    fy: 575.8157,
    cx: 314.5,
    cy: 235.5,
    min_range_m: 0.8,
    max_range_m: 3.5,
};

impl Intrinsics {
    /// The same camera at another resolution (focal lengths and principal point scaled).
    pub fn scaled(&self, width: u32, height: u32) -> Self {
        let sx = f64::from(width) / f64::from(self.width);
        let sy = f64::from(height) / f64::from(self.height);
        Self {
            width,
            height,
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            ..*self
        }
    }
}

/// science §1.8 axial noise of the Xtion (Nguyen et al. 2012): σ_z = 0.0012 + 0.0019·(z − 0.4)², m.
pub fn axial_noise_sigma(z: f64) -> f64 {
    0.0012 + 0.0019 * (z - 0.4).powi(2)
}

/// science §1.8 depth quantisation step at depth z: Δz ≈ 2.9·10⁻³·z², m.
pub fn depth_step(z: f64) -> f64 {
    2.9e-3 * z * z
}

/// Where the rig's camera looks from and at (world frame), m; up is world +z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPlacement {
    /// The optical centre.
    pub eye: [f64; 3],
    /// A point on the optical axis.
    pub target: [f64; 3],
}

/// \[I\] The S0 camera: about 1 m from the object, looking down at it at about 33°.
pub const CAMERA: CameraPlacement = CameraPlacement {
    eye: [0.30, -0.85, 0.55],
    target: [0.30, 0.0, 0.03],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_sees_the_object_within_range() {
        let d: f64 = (0..3)
            .map(|i| (CAMERA.eye[i] - [PRESENT_AT[0], PRESENT_AT[1], 0.03][i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d > XTION.min_range_m && d < 1.2, "{d}");
    }

    #[test]
    fn scaled_intrinsics_keep_the_field_of_view() {
        let half = XTION.scaled(320, 240);
        assert!((half.fx - XTION.fx / 2.0).abs() < 1e-12);
        assert!((half.cx - 157.0).abs() < 1e-9);
        assert!((axial_noise_sigma(1.0) - (0.0012 + 0.0019 * 0.36)).abs() < 1e-15);
    }

    #[test]
    fn objects_match_spec_sizes() {
        assert_eq!(CUBE.height(), 0.05);
        assert!((PIN.height() - 0.12).abs() < 1e-12);
    }
}
