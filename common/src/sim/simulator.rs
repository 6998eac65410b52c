//! The evaluation loop: build the gait tables, spawn the robot, step the physics at 240 Hz while
//! the servos follow the tables, and stop at the first contact map building forbids.

use super::hulls::{Hulls, TriangleMesh};
use super::outcome::{failed, Evaluation, Termination};
use super::parts::Part;
use super::settings::SimSettings;
use super::world::{LinkShape, World};
use crate::hexapod::controller::{GaitController, SAMPLES_PER_CYCLE};
use crate::hexapod::genome::Genome;
use crate::hexapod::robot::{JointKind, ModelError, RobotModel, JOINTS_PER_LEG, LEG_COUNT};
use std::sync::Arc;

/// Joint angles a failed leg is locked at: coxa 0, femur +pi/2, tibia -150 deg.
pub const LOCKED_LEG_ANGLES: [f64; JOINTS_PER_LEG] =
    [0.0, std::f64::consts::FRAC_PI_2, -2.6179938779914944];

/// Which robot is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Intact robot; self-collision or body-ground contact ends the run.
    MapBuilding,
    /// Legs marked `true` (index 0 = leg 1) are locked out of the way; the run never ends early.
    Damaged {
        /// Which legs failed.
        failed: [bool; LEG_COUNT],
    },
}

impl Mode {
    /// The evaluation for a robot with `failed` legs: map building when none failed.
    pub fn with_failed(failed: crate::hexapod::damage::FailedLegs) -> Mode {
        if failed == crate::hexapod::damage::FailedLegs::default() {
            Mode::MapBuilding
        } else {
            Mode::Damaged { failed: failed.0 }
        }
    }
}

/// Everything observed at one physics step, for traces.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    /// The physics step, from 0.
    pub step: usize,
    /// Simulated time, s.
    pub time: f64,
    /// Base position (x, y, z), m.
    pub position: [f64; 3],
    /// Base orientation as roll, pitch, yaw, rad: the rotation is yaw about world z, then pitch
    /// about y, then roll about x (R = Rz Ry Rx, PyBullet's convention), so yaw is the heading.
    pub orientation: [f64; 3],
    /// Joint angles by leg and joint, rad.
    pub joints: [[f64; JOINTS_PER_LEG]; LEG_COUNT],
    /// What the servos were told, rad.
    pub targets: [[f64; JOINTS_PER_LEG]; LEG_COUNT],
    /// Which feet touched the ground.
    pub feet: [bool; LEG_COUNT],
    /// Every link body's world pose (x, y, z, quaternion x, y, z, w), in the order of
    /// [`Simulator::link_shapes`]'s links.
    pub links: Vec<[f32; 7]>,
}

/// Evaluates genomes: holds the robot and the controller, builds a fresh world per evaluation.
#[derive(Clone, Debug)]
pub struct Simulator {
    model: RobotModel,
    controller: GaitController,
    /// The links' collision hulls of map building.
    hulls: Arc<Hulls>,
    /// The physics settings every evaluation uses.
    pub settings: SimSettings,
}

impl Simulator {
    /// A simulator of the embedded robot.
    pub fn new(settings: SimSettings) -> Result<Simulator, ModelError> {
        let model = RobotModel::embedded()?;
        let controller = GaitController::new(&model);
        let hulls = Arc::new(Hulls::new(&model));
        Ok(Simulator {
            model,
            controller,
            hulls,
            settings,
        })
    }

    /// Evaluates `genome`; infeasible genomes are reported without simulating.
    pub fn evaluate(&self, genome: &Genome, mode: Mode) -> Evaluation {
        self.run(genome, mode, None)
    }

    /// An adaptation trial: the performance of `genes` on the robot with `failed` legs (the
    /// damaged-robot evaluation, never stopped early). Genes that are not a valid genome, or an
    /// infeasible gait, walk nowhere: 0.
    pub fn trial(&self, genes: &[f64], failed: &crate::hexapod::damage::FailedLegs) -> f64 {
        Genome::new(genes).map_or(0.0, |genome| {
            self.evaluate(&genome, Mode::Damaged { failed: failed.0 })
                .performance
        })
    }

    /// The robot's links (their parts, in the order a [`StepRecord`] lists their poses) and
    /// their collision shapes, each in its link's frame.
    pub fn link_shapes(&self) -> (Vec<Part>, Vec<LinkShape>) {
        let world = World::new(
            &self.model,
            &self.settings,
            0.0,
            &[[0.0; JOINTS_PER_LEG]; LEG_COUNT],
            &[false; LEG_COUNT],
            None,
        );
        (world.link_parts(), world.link_shapes())
    }

    /// Every link's hull (the convex hull of the paper robot's mesh of it, which map building
    /// collides) as a triangle mesh in its link's frame, in the order of
    /// [`Simulator::link_shapes`]'s parts: how a replay draws the robot.
    pub fn link_hulls(&self) -> Vec<TriangleMesh> {
        self.link_shapes()
            .0
            .into_iter()
            .map(|part| self.hulls.triangles(part))
            .collect()
    }

    /// As [`Simulator::evaluate`], calling `trace` after every physics step.
    pub fn evaluate_traced(
        &self,
        genome: &Genome,
        mode: Mode,
        mut trace: impl FnMut(&StepRecord),
    ) -> Evaluation {
        self.run(genome, mode, Some(&mut trace))
    }

    /// The evaluation loop; step records are only assembled when someone traces.
    fn run(
        &self,
        genome: &Genome,
        mode: Mode,
        mut trace: Option<&mut dyn FnMut(&StepRecord)>,
    ) -> Evaluation {
        let table = match self.controller.build(genome) {
            Ok(table) => table,
            Err(why) => return failed(Termination::Infeasible(why)),
        };
        let failed_legs = match mode {
            Mode::MapBuilding => [false; LEG_COUNT],
            Mode::Damaged { failed } => failed,
        };
        let targets_at = |sample: usize| -> [[f64; JOINTS_PER_LEG]; LEG_COUNT] {
            std::array::from_fn(|leg| {
                if failed_legs[leg] {
                    LOCKED_LEG_ANGLES
                } else {
                    table.legs[leg].targets[sample]
                }
            })
        };
        let height = genome.decode().h;
        let mut world = World::new(
            &self.model,
            &self.settings,
            height,
            &targets_at(0),
            &failed_legs,
            (mode == Mode::MapBuilding).then_some(&self.hulls),
        );
        let steps = self.settings.steps();
        let mut contact_steps = [0usize; LEG_COUNT];
        for step in 0..steps {
            let targets = targets_at(step % SAMPLES_PER_CYCLE);
            world.command(&targets, self.settings.servo_gain);
            if let Some((first, second)) = world.hull_contact() {
                return failed(match second {
                    Part::Ground => Termination::BodyGround { step, part: first },
                    _ => Termination::RobotCollision {
                        step,
                        first,
                        second,
                    },
                });
            }
            world.physics.step();

            let mut feet = [false; LEG_COUNT];
            // Only the feet: in map building the hulls judged the rest before the step, and a
            // damaged robot's other contacts end nothing.
            for pair in world.contacts(self.settings.contact_distance) {
                if let (Part::Ground, Part::Leg { leg, link })
                | (Part::Leg { leg, link }, Part::Ground) = pair
                {
                    if link == JointKind::Tibia {
                        feet[leg - 1] = true;
                    }
                }
            }
            let base = world.physics.bodies[world.base].position();
            if !base.translation.is_finite() || !base.rotation.is_finite() {
                return failed(Termination::NonFinite { step });
            }
            for (count, &on) in contact_steps.iter_mut().zip(&feet) {
                *count += on as usize;
            }
            if let Some(trace) = trace.as_mut() {
                let (yaw, pitch, roll) = base.rotation.to_euler(rapier3d::glamx::EulerRot::ZYX);
                trace(&StepRecord {
                    step,
                    time: (step + 1) as f64 * self.settings.dt,
                    position: base.translation.to_array().map(f64::from),
                    orientation: [roll, pitch, yaw].map(f64::from),
                    joints: world.joint_angles(),
                    targets,
                    feet,
                    links: world.link_poses(),
                });
            }
        }
        let x = world.physics.bodies[world.base].position().translation.x as f64;
        Evaluation {
            performance: x,
            descriptor: contact_steps.map(|c| c as f64 / steps as f64),
            termination: Termination::Completed,
        }
    }
}
