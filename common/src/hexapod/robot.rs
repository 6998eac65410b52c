//! The hexapod's description: the project's own URDF (embedded in the binary) loaded into typed
//! legs, joints and limits, so that the controller and the simulator read one source of truth.

use rapier3d_urdf::urdf_rs;
use std::fmt;

/// The robot's URDF, written for this project from the specification's tables.
pub const HEXAPOD_URDF: &str = include_str!("../../robot/hexapod.urdf");

/// Number of legs; legs are numbered 1..=6 counter-clockwise from the front left.
pub const LEG_COUNT: usize = 6;
/// Joints per leg: coxa, femur, tibia.
pub const JOINTS_PER_LEG: usize = 3;

/// Why a URDF could not become a [`RobotModel`].
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The XML is not a URDF (the parser's message).
    #[error("the robot URDF does not parse: {0}")]
    Parse(String),
    /// A link or joint the hexapod needs is absent (its name).
    #[error("the robot URDF has no {0}")]
    Missing(String),
    /// An element is there but unusable.
    #[error("the robot URDF's {name} is wrong: {why}")]
    Invalid {
        /// The element, e.g. "joint coxa_1".
        name: String,
        /// What is wrong with it.
        why: String,
    },
}

/// The three joints of a leg, proximal first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// The hip joint, turning the leg about the vertical.
    Coxa,
    /// The knee-like joint lifting the upper leg.
    Femur,
    /// The joint between upper and lower leg.
    Tibia,
}

impl JointKind {
    /// All joints of a leg in kinematic order.
    pub const ALL: [JointKind; JOINTS_PER_LEG] =
        [JointKind::Coxa, JointKind::Femur, JointKind::Tibia];

    /// The name used in URDF joint and link names and in CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Coxa => "coxa",
            JointKind::Femur => "femur",
            JointKind::Tibia => "tibia",
        }
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Position limits and actuator ratings of one revolute joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest position, rad.
    pub lower: f64,
    /// Highest position, rad.
    pub upper: f64,
    /// Maximum torque, N m.
    pub effort: f64,
    /// Maximum speed, rad/s.
    pub velocity: f64,
}

impl JointLimits {
    /// The nearest position inside the limits.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }
}

/// One revolute joint as the URDF gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// The joint's URDF name.
    pub name: String,
    /// The link it hangs from.
    pub parent_link: String,
    /// The link it moves.
    pub child_link: String,
    /// Origin of the child frame in the parent frame, m.
    pub origin_xyz: [f64; 3],
    /// Roll, pitch, yaw of the child frame in the parent frame, rad.
    pub origin_rpy: [f64; 3],
    /// The rotation axis in the child frame.
    pub axis: [f64; 3],
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
}

/// Mass properties of one link (inertia about the COM, axes of the link frame).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// The link's URDF name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: [f64; 3],
    /// ixx, ixy, ixz, iyy, iyz, izz.
    pub inertia: [f64; 6],
}

/// One leg: its mount and its three joints.
#[derive(Clone, Debug, PartialEq)]
pub struct LegSpec {
    /// Leg number, 1..=6.
    pub number: usize,
    /// Mount yaw psi_i in the base frame, rad.
    pub mount_yaw: f64,
    /// Coxa joint position in the base frame, m.
    pub mount_xyz: [f64; 3],
    /// Coxa, femur, tibia.
    pub joints: [JointSpec; JOINTS_PER_LEG],
    /// Coxa, femur, tibia links.
    pub links: [LinkSpec; JOINTS_PER_LEG],
}

/// Kinematic lengths of a leg, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegLengths {
    /// Coxa joint to femur joint.
    pub l1: f64,
    /// Femur joint to tibia joint.
    pub l2: f64,
    /// Tibia joint to the foot point.
    pub l3: f64,
}

/// The typed robot description everything else is built from.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// The body.
    pub base: LinkSpec,
    /// The legs, leg 1 first.
    pub legs: [LegSpec; LEG_COUNT],
    /// Link lengths shared by every leg.
    pub lengths: LegLengths,
    /// Radius of the foot sphere at the end of each tibia, m.
    pub foot_radius: f64,
    /// The parsed URDF, for the simulator's loader.
    pub urdf: urdf_rs::Robot,
}

impl RobotModel {
    /// The robot shipped with gaitmap.
    pub fn embedded() -> Result<RobotModel, ModelError> {
        RobotModel::from_urdf_str(HEXAPOD_URDF)
    }

    /// Loads a hexapod whose names follow the embedded model's convention
    /// (`base_link`, `coxa_i`, `femur_i`, `tibia_i`, `{coxa,femur,tibia}_joint_i`, a `foot` sphere).
    pub fn from_urdf_str(text: &str) -> Result<RobotModel, ModelError> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        let base = link_spec(&urdf, "base_link")?;
        let mut legs = Vec::with_capacity(LEG_COUNT);
        for number in 1..=LEG_COUNT {
            let joints =
                JointKind::ALL.map(|kind| joint_spec(&urdf, &format!("{kind}_joint_{number}")));
            let [coxa, femur, tibia] = joints;
            let joints = [coxa?, femur?, tibia?];
            let links = JointKind::ALL.map(|kind| link_spec(&urdf, &format!("{kind}_{number}")));
            let [coxa_link, femur_link, tibia_link] = links;
            let links = [coxa_link?, femur_link?, tibia_link?];
            for (joint, link) in joints.iter().zip(&links) {
                if joint.child_link != link.name {
                    return Err(ModelError::Invalid {
                        name: joint.name.clone(),
                        why: format!("its child is {}, expected {}", joint.child_link, link.name),
                    });
                }
            }
            legs.push(LegSpec {
                number,
                mount_yaw: joints[0].origin_rpy[2],
                mount_xyz: joints[0].origin_xyz,
                joints,
                links,
            });
        }
        let legs: [LegSpec; LEG_COUNT] =
            legs.try_into().expect("exactly LEG_COUNT legs were pushed");
        let (foot_centre, foot_radius) = foot_sphere(&urdf, "tibia_1")?;
        let lengths = LegLengths {
            l1: legs[0].joints[1].origin_xyz[0],
            l2: legs[0].joints[2].origin_xyz[0],
            l3: foot_centre + foot_radius,
        };
        Ok(RobotModel {
            base,
            legs,
            lengths,
            foot_radius,
            urdf,
        })
    }

    /// Mass of the whole robot, kg.
    pub fn total_mass(&self) -> f64 {
        self.base.mass
            + self
                .legs
                .iter()
                .flat_map(|leg| leg.links.iter())
                .map(|l| l.mass)
                .sum::<f64>()
    }

    /// Limits of one joint kind (the same on every leg of this robot; leg 1's are returned).
    pub fn limits(&self, kind: JointKind) -> JointLimits {
        self.legs[0].joints[kind as usize].limits
    }
}

fn link_spec(urdf: &urdf_rs::Robot, name: &str) -> Result<LinkSpec, ModelError> {
    let link = urdf
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| ModelError::Missing(format!("link {name}")))?;
    let i = &link.inertial.inertia;
    Ok(LinkSpec {
        name: name.to_string(),
        mass: link.inertial.mass.value,
        com: link.inertial.origin.xyz.0,
        inertia: [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    })
}

fn joint_spec(urdf: &urdf_rs::Robot, name: &str) -> Result<JointSpec, ModelError> {
    let joint = urdf
        .joints
        .iter()
        .find(|j| j.name == name)
        .ok_or_else(|| ModelError::Missing(format!("joint {name}")))?;
    if !matches!(joint.joint_type, urdf_rs::JointType::Revolute) {
        return Err(ModelError::Invalid {
            name: name.to_string(),
            why: "it is not revolute".into(),
        });
    }
    let l = &joint.limit;
    if !(l.lower < l.upper && l.effort > 0.0 && l.velocity > 0.0) {
        return Err(ModelError::Invalid {
            name: name.to_string(),
            why: "its limits need lower < upper and positive effort and velocity".into(),
        });
    }
    Ok(JointSpec {
        name: name.to_string(),
        parent_link: joint.parent.link.clone(),
        child_link: joint.child.link.clone(),
        origin_xyz: joint.origin.xyz.0,
        origin_rpy: joint.origin.rpy.0,
        axis: joint.axis.xyz.0,
        limits: JointLimits {
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
        },
    })
}

/// The x of the foot sphere's centre and its radius in the tibia frame.
fn foot_sphere(urdf: &urdf_rs::Robot, tibia: &str) -> Result<(f64, f64), ModelError> {
    let link = urdf.links.iter().find(|l| l.name == tibia);
    link.into_iter()
        .flat_map(|l| l.collision.iter())
        .find_map(|c| match (&c.name, &c.geometry) {
            (Some(n), urdf_rs::Geometry::Sphere { radius }) if n == "foot" => {
                Some((c.origin.xyz.0[0], *radius))
            }
            _ => None,
        })
        .ok_or_else(|| ModelError::Missing(format!("foot sphere on {tibia}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn model() -> RobotModel {
        RobotModel::embedded().expect("the embedded URDF loads")
    }

    #[test]
    fn total_mass_matches_the_spec() {
        assert!(
            (model().total_mass() - 3.467).abs() < 5e-4,
            "mass {}",
            model().total_mass()
        );
    }

    #[test]
    fn kinematic_lengths_match_the_spec() {
        let l = model().lengths;
        assert_eq!((l.l1, l.l2), (0.05317, 0.10188));
        assert!((l.l3 - 0.14735).abs() < 1e-12);
    }

    #[test]
    fn joint_table_matches_the_spec() {
        let m = model();
        let expected = [
            (JointKind::Coxa, -1.745, 1.745, 3.464, 7.686),
            (JointKind::Femur, -2.618, 2.269, 5.194, 5.289),
            (JointKind::Tibia, -2.967, 2.269, 3.464, 7.686),
        ];
        for leg in &m.legs {
            let psi = (leg.number - 1) as f64 * PI / 3.0;
            assert!(
                (leg.mount_yaw - psi).abs() < 1e-12,
                "leg {} yaw",
                leg.number
            );
            let [x, y, z] = leg.mount_xyz;
            assert!(
                (x - 0.12529 * psi.cos()).abs() < 1e-8 && (y - 0.12529 * psi.sin()).abs() < 1e-8
            );
            assert_eq!(z, -0.014);
            for (joint, (kind, lo, hi, eff, vel)) in leg.joints.iter().zip(expected) {
                assert_eq!(joint.name, format!("{kind}_joint_{}", leg.number));
                assert_eq!(joint.axis, [0.0, 0.0, 1.0]);
                assert_eq!(
                    joint.limits,
                    JointLimits {
                        lower: lo,
                        upper: hi,
                        effort: eff,
                        velocity: vel
                    }
                );
            }
            assert_eq!(leg.joints[1].origin_xyz, [0.05317, 0.0, 0.0]);
            assert!((leg.joints[1].origin_rpy[0] - PI / 2.0).abs() < 1e-12);
            assert_eq!(leg.joints[2].origin_xyz, [0.10188, 0.0, 0.0]);
            assert_eq!(leg.joints[0].parent_link, "base_link");
        }
    }

    #[test]
    fn link_masses_and_inertias_match_the_spec() {
        let m = model();
        assert_eq!(m.base.mass, 1.320);
        assert_eq!(
            m.base.inertia,
            [5.25450858e-3, 0.0, 0.0, 5.25450858e-3, 0.0, 1.014754381e-2]
        );
        for leg in &m.legs {
            let masses: Vec<f64> = leg.links.iter().map(|l| l.mass).collect();
            assert_eq!(masses, [0.14645, 0.05752, 0.15389]);
            assert_eq!(leg.links[2].com, [3.309e-2, 7.96e-3, -2.0e-5]);
            assert_eq!(leg.links[2].inertia[4], 4.968e-8);
        }
    }

    #[test]
    fn a_broken_urdf_is_a_clear_error() {
        let err = RobotModel::from_urdf_str("<robot name='x'>").unwrap_err();
        assert!(
            err.to_string().starts_with("the robot URDF does not parse"),
            "{err}"
        );
        let missing = HEXAPOD_URDF.replace("tibia_joint_4", "tibia_joint_x");
        let err = RobotModel::from_urdf_str(&missing).unwrap_err();
        assert_eq!(err.to_string(), "the robot URDF has no joint tibia_joint_4");
    }
}
