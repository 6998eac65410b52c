//! The settings of an evaluation: its length and time step, the servos, friction, damping and
//! the solver. The defaults are the paper's robot, tuned for fidelity to the reference simulator.

use crate::hexapod::controller::SAMPLES_PER_CYCLE;

/// Physics and servo settings of an evaluation. The defaults are the paper's robot.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    /// Evaluation length, s (the paper: 5).
    pub duration: f64,
    /// Physics and controller step, s.
    pub dt: f64,
    /// Servo gain: desired velocity = gain * (target - position), 1/s.
    pub servo_gain: f64,
    /// Damping of Rapier's velocity motor (large: the servo tracks its desired velocity stiffly).
    pub servo_damping: f32,
    /// A foot touches the ground when its tibia's solids are within this separation of it, m:
    /// the separation at which bred offspring's duty factors agree best with the reference's
    /// (docs/simulation.md gives the agreement).
    pub contact_distance: f32,
    /// Friction on the ground and the tibias (combined by multiplication).
    pub foot_friction: f32,
    /// Friction on every other link.
    pub link_friction: f32,
    /// Velocity damping on every degree of freedom.
    pub dof_damping: f32,
    /// Rapier substeps per step.
    pub solver_iterations: usize,
    /// Rapier's inner PGS iterations per substep (PyBullet solves 50): with friction in every
    /// iteration, the fewest at which the tripod under each of the 21 damage combinations stays
    /// within 0.03 m/s of the reference (fewer let a damaged tripod turn; docs/lab-notes.md).
    pub pgs_iterations: usize,
    /// Solve friction in every PGS iteration, not only in Rapier's single relaxation pass
    /// after them (its default): otherwise friction gets one iteration however many the
    /// solver runs, and dragged feet stick.
    pub friction_in_bias_pass: bool,
    /// Natural frequency of Rapier's soft contacts, Hz (also against the ground). PyBullet's
    /// contacts are rigid; Rapier's defaults (30 Hz, 60 against fixed bodies) let loaded feet
    /// sink and stick.
    pub contact_frequency: f32,
    /// Rapier's length unit (scales its allowed penetration and prediction distance), m.
    pub length_unit: f32,
    /// Contact prediction distance, m (at least `contact_distance`, or near contacts go unseen;
    /// hulls see their margins beyond it).
    pub prediction_distance: f32,
    /// Largest impulse per step that holds a failed leg's joint still, N m s. A failed leg is
    /// never commanded: as in the reference simulator it stays under PyBullet's default joint
    /// motor (velocity 0, max impulse 1.0 per step, no position correction), far stronger than
    /// the servo's rated effort, so a loaded leg drifts a few degrees but never gives way.
    pub locked_leg_impulse: f64,
    /// The margin around each link's collision hull in the reference (PyBullet's for a URDF
    /// mesh): the separations it reports are the hulls' less twice this, m.
    pub hull_margin: f32,
    /// Bullet's contact-breaking threshold per metre of a link's bounding radius: two links'
    /// contact is reported once their margins are nearer than the smaller link's threshold.
    pub breaking_threshold_factor: f64,
}

impl Default for SimSettings {
    fn default() -> SimSettings {
        SimSettings {
            duration: 5.0,
            dt: 1.0 / SAMPLES_PER_CYCLE as f64,
            servo_gain: 24.0,
            servo_damping: 1.0e4,
            contact_distance: 0.002,
            foot_friction: 0.7,
            link_friction: 0.5,
            dof_damping: 0.04,
            solver_iterations: 1,
            pgs_iterations: 24,
            friction_in_bias_pass: true,
            contact_frequency: 120.0,
            length_unit: 0.1,
            prediction_distance: 0.004,
            locked_leg_impulse: 1.0,
            hull_margin: 0.001,
            breaking_threshold_factor: 0.02,
        }
    }
}

/// The longest walk a caller may ask for, s: an hour of simulated walking.
pub const MAX_DURATION: f64 = 3600.0;

/// A walk length outside (0, [`MAX_DURATION`]] seconds.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("the duration must be more than 0 and at most {MAX_DURATION} seconds, not {0}")]
pub struct DurationError(pub f64);

impl SimSettings {
    /// The default settings with walks of `duration` seconds, which must be positive and at
    /// most [`MAX_DURATION`] (a caller's value: the Python package, the batch service).
    pub fn walking(duration: f64) -> Result<SimSettings, DurationError> {
        if !(duration > 0.0 && duration <= MAX_DURATION) {
            return Err(DurationError(duration));
        }
        Ok(SimSettings {
            duration,
            ..SimSettings::default()
        })
    }

    /// Number of physics steps in one evaluation.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }

    /// The torque that holds a failed leg's joint: the hold impulse spread over one step, N m.
    pub fn locked_leg_torque(&self) -> f64 {
        self.locked_leg_impulse / self.dt
    }
}
