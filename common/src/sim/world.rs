//! Builds one physics world: the URDF robot as a Rapier multibody (z up, 240 Hz), the ground
//! plane, friction and damping, the contact filtering of the spec, and the velocity servos.
//! In map building the links' hulls judge every contact but the feet's (see [`super::hulls`]).
//! A world is built per evaluation and owns nothing that outlives it.

use super::hulls::{HullWatch, Hulls};
use super::parts::Part;
use super::settings::SimSettings;
use crate::hexapod::robot::{JointKind, JointLimits, RobotModel, JOINTS_PER_LEG, LEG_COUNT};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use std::path::Path;
use std::sync::Arc;

const GROUP_BASE: Group = Group::GROUP_1;
const GROUP_FEMUR: Group = Group::GROUP_2;
const GROUP_GROUND: Group = Group::GROUP_3;

/// The group bit that marks every link of leg `leg` (1..=6).
fn leg_group(leg: usize) -> Group {
    Group::from_bits_truncate(1 << (3 + leg))
}

/// Collision groups of the solid primitives. In map building the hulls judge every contact but
/// the feet's, so only the tibias meet the ground and nothing else meets anything. Otherwise
/// those of spec 1.5: base-femur pairs never collide, and the links of a locked (failed) leg
/// ignore each other. Parent-child pairs are excluded by the joints.
fn groups(part: Part, failed: &[bool; LEG_COUNT], map_building: bool) -> InteractionGroups {
    if map_building {
        let (membership, filter) = match part {
            Part::Ground => (GROUP_GROUND, Group::ALL),
            Part::Leg {
                leg,
                link: JointKind::Tibia,
            } => (leg_group(leg), GROUP_GROUND),
            _ => (Group::NONE, Group::NONE),
        };
        return InteractionGroups::new(membership, filter, InteractionTestMode::And);
    }
    let (membership, filter) = match part {
        Part::Ground => (GROUP_GROUND, Group::ALL),
        Part::Base => (GROUP_BASE, Group::ALL - GROUP_FEMUR),
        Part::Leg { leg, link } => {
            let mut membership = leg_group(leg);
            let mut filter = Group::ALL;
            if link == JointKind::Femur {
                membership |= GROUP_FEMUR;
                filter -= GROUP_BASE;
            }
            if failed[leg - 1] {
                filter -= leg_group(leg);
            }
            (membership, filter)
        }
    };
    InteractionGroups::new(membership, filter, InteractionTestMode::And)
}

/// One servo-driven joint of the multibody.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    /// Link index inside the multibody.
    pub link: usize,
    pub limits: JointLimits,
}

/// A ready-to-step world with the handles the evaluation needs.
pub struct World {
    pub physics: PhysicsWorld,
    pub base: RigidBodyHandle,
    pub multibody: MultibodyJointHandle,
    /// Servos by leg (0-based) and joint.
    pub servos: [[Servo; JOINTS_PER_LEG]; LEG_COUNT],
    /// Failed legs (0-based): held still, never commanded.
    failed: [bool; LEG_COUNT],
    /// Part of every collider, indexed by the collider handle's index.
    parts: Vec<Option<Part>>,
    /// Every link's rigid body and part, in the URDF's link order.
    links: Vec<(RigidBodyHandle, Part)>,
    /// The map-building rule on the links' hulls, in map building.
    watch: Option<HullWatch>,
    /// The links' poses, kept to spare an allocation per step.
    poses: Vec<Pose>,
}

/// One collision shape of a link, in the link body's frame: what a replay draws.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkShape {
    /// The link (index into [`World::link_poses`]).
    pub link: usize,
    /// `box` (`size` holds the half extents), `cylinder` (radius, half height, along the
    /// local y axis) or `sphere` (radius).
    pub kind: &'static str,
    /// The shape's dimensions, m.
    pub size: Vec<f32>,
    /// Its pose in the link's frame: x, y, z, then the rotation quaternion x, y, z, w.
    pub pose: [f32; 7],
}

/// A pose as x, y, z and quaternion x, y, z, w.
fn pose_array(pose: &Pose) -> [f32; 7] {
    let (t, r) = (pose.translation, pose.rotation);
    [t.x, t.y, t.z, r.x, r.y, r.z, r.w]
}

impl World {
    /// Spawns the robot: base at height `height`, yaw +pi/6, joints at `initial` angles; with
    /// `hulls`, for map building.
    pub fn new(
        model: &RobotModel,
        settings: &SimSettings,
        height: f64,
        initial: &[[f64; JOINTS_PER_LEG]; LEG_COUNT],
        failed: &[bool; LEG_COUNT],
        hulls: Option<&Arc<Hulls>>,
    ) -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -9.81);
        let p = &mut physics.integration_parameters;
        p.dt = settings.dt as Real;
        p.length_unit = settings.length_unit;
        p.num_solver_iterations = settings.solver_iterations;
        p.num_internal_pgs_iterations = settings.pgs_iterations;
        p.normalized_prediction_distance = settings.prediction_distance / settings.length_unit;
        p.contact_softness.natural_frequency = settings.contact_frequency;
        p.static_contact_softness.natural_frequency = settings.contact_frequency;
        p.friction_in_bias_pass = settings.friction_in_bias_pass;

        let options = UrdfLoaderOptions {
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(settings.link_friction)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0),
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            enable_joint_collisions: false,
            ..UrdfLoaderOptions::default()
        };
        let mut robot = UrdfRobot::from_robot(&model.urdf, options, Path::new("."));
        robot.append_transform(&Pose::new(
            Vector::new(0.0, 0.0, height as Real),
            Vector::new(0.0, 0.0, std::f32::consts::FRAC_PI_6),
        ));

        let mut link_parts = Vec::with_capacity(robot.links.len());
        for link in &mut robot.links {
            let name = &model.urdf.links[link.urdf_link_index].name;
            let part = part_of_link(name);
            for collider in &mut link.colliders {
                collider
                    .collider
                    .set_collision_groups(groups(part, failed, hulls.is_some()));
                if matches!(
                    part,
                    Part::Leg {
                        link: JointKind::Tibia,
                        ..
                    }
                ) {
                    collider.collider.set_friction(settings.foot_friction);
                }
            }
            link_parts.push(part);
        }
        let urdf_joint_names: Vec<String> = robot
            .joints
            .iter()
            .map(|j| model.urdf.joints[j.urdf_joint_index].name.clone())
            .collect();

        let handles = robot.insert_using_multibody_joints(
            &mut physics.bodies,
            &mut physics.colliders,
            &mut physics.multibody_joints,
            UrdfMultibodyOptions::empty(),
        );

        let mut parts = Vec::new();
        let links = handles
            .links
            .iter()
            .zip(&link_parts)
            .map(|(link, part)| (link.body, *part))
            .collect();
        for (link, part) in handles.links.iter().zip(&link_parts) {
            for collider in &link.colliders {
                record_part(&mut parts, collider.handle, *part);
            }
        }
        let base = handles.links[link_parts
            .iter()
            .position(|p| *p == Part::Base)
            .expect("base link")]
        .body;

        let ground = physics.colliders.insert(
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                .friction(settings.foot_friction)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0)
                .collision_groups(groups(Part::Ground, failed, hulls.is_some())),
        );
        record_part(&mut parts, ground, Part::Ground);

        let mut servo_links = [[usize::MAX; JOINTS_PER_LEG]; LEG_COUNT];
        let mut multibody = None;
        for (joint, name) in handles.joints.iter().zip(&urdf_joint_names) {
            let handle = joint
                .joint
                .expect("every URDF joint becomes a multibody joint");
            let (mb, link) = physics
                .multibody_joints
                .get(handle)
                .expect("inserted joint");
            let _ = mb;
            let (leg, kind) = joint_of_name(name);
            servo_links[leg - 1][kind as usize] = link;
            multibody = Some(handle);
        }
        let multibody = multibody.expect("the robot has joints");
        let servos = std::array::from_fn(|leg| {
            std::array::from_fn(|j| Servo {
                link: servo_links[leg][j],
                limits: model.legs[leg].joints[j].limits,
            })
        });

        let watch = hulls.map(|h| HullWatch::new(h.clone(), &link_parts, settings));
        let mut world = World {
            physics,
            base,
            multibody,
            servos,
            failed: *failed,
            parts,
            links,
            watch,
            poses: Vec::new(),
        };
        world.pose_joints(initial, settings);
        world
    }

    /// Puts every joint at `angles` with zero velocity and sets the servos' damping and effort;
    /// a failed leg's joints get the hold of [`SimSettings::locked_leg_impulse`] instead.
    fn pose_joints(&mut self, angles: &[[f64; JOINTS_PER_LEG]; LEG_COUNT], settings: &SimSettings) {
        let (mb, _) = self
            .physics
            .multibody_joints
            .get_mut(self.multibody)
            .expect("robot multibody");
        let mut displacement = vec![0.0; mb.ndofs()];
        for (leg, servos) in self.servos.iter().enumerate() {
            for (j, servo) in servos.iter().enumerate() {
                let max_torque = if self.failed[leg] {
                    settings.locked_leg_torque()
                } else {
                    servo.limits.effort
                };
                let link = mb.link_mut(servo.link).expect("servo link");
                displacement[link.assembly_id()] = angles[leg][j] as Real;
                link.joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, 0.0, settings.servo_damping)
                    .set_motor_max_force(JointAxis::AngX, max_torque as Real);
            }
        }
        mb.apply_displacements(&displacement);
        mb.damping_mut().fill(settings.dof_damping);
        mb.forward_kinematics(&self.physics.bodies, true);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
    }

    /// Current joint angles, by leg and joint.
    pub fn joint_angles(&self) -> [[f64; JOINTS_PER_LEG]; LEG_COUNT] {
        let (mb, _) = self
            .physics
            .multibody_joints
            .get(self.multibody)
            .expect("robot multibody");
        self.servos.map(|servos| {
            servos.map(|s| mb.link(s.link).expect("servo link").joint.coords()[3] as f64)
        })
    }

    /// Sets every working servo's desired velocity: clamp(gain * (target - q), -v_max, v_max).
    /// Failed legs are left alone. Then switches each joint's position limit on only for a step
    /// in which it can act (see [`limit_can_act`]).
    pub fn command(&mut self, targets: &[[f64; JOINTS_PER_LEG]; LEG_COUNT], gain: f64) {
        let inv_dt = self.physics.integration_parameters.inv_dt();
        let (mb, _) = self
            .physics
            .multibody_joints
            .get_mut(self.multibody)
            .expect("robot multibody");
        let legs = self.servos.iter().zip(targets).zip(&self.failed);
        for ((servos, leg_targets), &failed) in legs {
            for (servo, &target) in servos.iter().zip(leg_targets) {
                let link = mb.link_mut(servo.link).expect("servo link");
                let q = link.joint.coords()[3];
                let data = &mut link.joint.data;
                if !failed {
                    let v_max = servo.limits.velocity;
                    let velocity = (gain * (target - q as f64)).clamp(-v_max, v_max);
                    let damping = data.motors[JointAxis::AngX as usize].damping;
                    data.set_motor_velocity(JointAxis::AngX, velocity as Real, damping);
                }
                let limits = &data.limits[JointAxis::AngX as usize];
                let velocity = data.motors[JointAxis::AngX as usize].target_vel;
                if limit_can_act(q, velocity, [limits.min, limits.max], inv_dt) {
                    data.limit_axes.insert(JointAxesMask::ANG_X);
                } else {
                    data.limit_axes.remove(JointAxesMask::ANG_X);
                }
            }
        }
    }

    /// Every link's part, in the order of [`World::link_poses`].
    pub fn link_parts(&self) -> Vec<Part> {
        self.links.iter().map(|(_, part)| *part).collect()
    }

    /// Every link body's world pose now (x, y, z, quaternion x, y, z, w).
    pub fn link_poses(&self) -> Vec<[f32; 7]> {
        self.links
            .iter()
            .map(|(body, _)| pose_array(self.physics.bodies[*body].position()))
            .collect()
    }

    /// The collision shapes of every link, in their link's frame.
    pub fn link_shapes(&self) -> Vec<LinkShape> {
        let mut shapes = Vec::new();
        for (index, (body, _)) in self.links.iter().enumerate() {
            for &collider in self.physics.bodies[*body].colliders() {
                let collider = &self.physics.colliders[collider];
                let shape = collider.shape();
                let (kind, size) = if let Some(b) = shape.as_cuboid() {
                    ("box", b.half_extents.to_array().to_vec())
                } else if let Some(c) = shape.as_cylinder() {
                    ("cylinder", vec![c.radius, c.half_height])
                } else if let Some(b) = shape.as_ball() {
                    ("sphere", vec![b.radius])
                } else {
                    continue;
                };
                shapes.push(LinkShape {
                    link: index,
                    kind,
                    size,
                    pose: collider
                        .position_wrt_parent()
                        .map_or([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], pose_array),
                });
            }
        }
        shapes
    }

    /// The part a collider belongs to.
    pub fn part(&self, collider: ColliderHandle) -> Option<Part> {
        self.parts
            .get(collider.into_raw_parts().0 as usize)
            .copied()
            .flatten()
    }

    /// In map building, the first pair of parts (or a part and the ground) whose hulls are in
    /// contact at the links' present poses: the contact the coming step's collision detection
    /// would report, as the reference reports it.
    pub fn hull_contact(&mut self) -> Option<(Part, Part)> {
        let watch = self.watch.as_mut()?;
        let bodies = &self.physics.bodies;
        self.poses.clear();
        self.poses
            .extend(self.links.iter().map(|(body, _)| *bodies[*body].position()));
        watch.contact(&self.poses)
    }

    /// Every contacting pair of parts whose closest contact point is within `distance`.
    pub fn contacts(&self, distance: Real) -> impl Iterator<Item = (Part, Part)> + '_ {
        self.physics.contact_pairs().filter_map(move |pair| {
            let rigid = pair.rigid()?;
            let near = rigid
                .manifolds
                .iter()
                .flat_map(|m| m.points.iter())
                .any(|p| p.dist <= distance);
            if !near {
                return None;
            }
            Some((self.part(pair.collider1)?, self.part(pair.collider2)?))
        })
    }
}

/// Whether a joint's position limit can change anything in the coming step. Rapier adds a row
/// for every enabled limit in every step, solved against the 24-DoF mass matrix in each PGS
/// iteration, but the row can only push while the joint is already past a limit, and the
/// limit's only other effect is to cap the motor's velocity at what reaches the limit in one
/// step. This is Rapier's own test for both (in its f32 arithmetic): with the limit switched off
/// whenever it is false, every step is bit for bit what it was with all limits on.
fn limit_can_act(q: Real, velocity: Real, [lower, upper]: [Real; 2], inv_dt: Real) -> bool {
    q < lower || upper < q || velocity < (lower - q) * inv_dt || velocity > (upper - q) * inv_dt
}

fn record_part(parts: &mut Vec<Option<Part>>, collider: ColliderHandle, part: Part) {
    let index = collider.into_raw_parts().0 as usize;
    if parts.len() <= index {
        parts.resize(index + 1, None);
    }
    parts[index] = Some(part);
}

fn part_of_link(name: &str) -> Part {
    if name == "base_link" {
        return Part::Base;
    }
    let (kind, leg) = name.split_once('_').expect("leg links are named kind_leg");
    let link = JointKind::ALL
        .into_iter()
        .find(|k| k.name() == kind)
        .expect("known link kind");
    Part::Leg {
        leg: leg.parse().expect("leg number"),
        link,
    }
}

fn joint_of_name(name: &str) -> (usize, JointKind) {
    let (kind, leg) = name
        .split_once("_joint_")
        .expect("joints are named kind_joint_leg");
    let kind = JointKind::ALL
        .into_iter()
        .find(|k| k.name() == kind)
        .expect("known joint kind");
    (leg.parse().expect("leg number"), kind)
}
