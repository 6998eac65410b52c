//! The trajectory gait controller: a genome becomes, for every leg, a table of 240 samples per
//! 1-s cycle (support on a straight line, swing on a 6th-order polynomial, rotated by the leg's
//! phase), each with its foot point and its joint targets. An unreachable sample makes the whole
//! genome infeasible, and the reason names the leg, the sample and the cause.

use crate::hexapod::genome::{GaitParams, Genome};
use crate::hexapod::kinematics::{forward, inverse, same_point, JointAngles, Point};
use crate::hexapod::robot::{JointKind, JointLimits, LegLengths, RobotModel, LEG_COUNT};
use std::f64::consts::PI;
use std::fmt;
use std::io::{self, Write};

/// Samples in one gait cycle (the controller runs at the physics rate).
pub const SAMPLES_PER_CYCLE: usize = 240;
/// Gait cycle period, s.
pub const CYCLE_PERIOD: f64 = 1.0;
/// Controller time step, s.
pub const CONTROL_DT: f64 = CYCLE_PERIOD / SAMPLES_PER_CYCLE as f64;
/// Walking direction in the base frame, between legs 1 and 6, rad.
pub const CRAB_ANGLE: f64 = -PI / 6.0;

/// Why one sample cannot be reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InfeasibleCause {
    /// Farther from the femur joint than femur plus tibia.
    OutOfReach {
        /// Distance from the femur joint, m.
        distance: f64,
    },
    /// Closer to the femur joint than the difference of femur and tibia.
    TooClose {
        /// Distance from the femur joint, m.
        distance: f64,
    },
    /// Inside the coxa length of the coxa axis.
    InsideCoxa {
        /// Distance from the coxa axis, m.
        radius: f64,
    },
    /// The trajectory produced a NaN or infinite coordinate.
    NotANumber,
    /// The IK result misses the point for another numerical reason.
    Mismatch {
        /// How far forward kinematics lands from the point, m.
        error: f64,
    },
}

/// Why a genome is not a gait the controller can run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Infeasible {
    /// The duty factor rounds to no swing samples, or support and swing do not fill the cycle.
    DutyFactorEdge {
        /// The leg, 1..=6.
        leg: usize,
        /// Its duty factor.
        beta: f64,
        /// Support samples per cycle.
        support: usize,
        /// Swing samples per cycle.
        swing: usize,
    },
    /// A trajectory sample is unreachable.
    Unreachable {
        /// The leg, 1..=6.
        leg: usize,
        /// The sample of the cycle, 0..240.
        sample: usize,
        /// The foot point in the leg frame, m.
        point: Point,
        /// Why it cannot be reached.
        cause: InfeasibleCause,
    },
}

impl fmt::Display for Infeasible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Infeasible::DutyFactorEdge {
                leg,
                beta,
                support,
                swing,
            } => write!(
                f,
                "leg {leg}: duty factor {beta} gives {support} support and {swing} swing samples \
                 (a cycle needs at least one swing sample and {SAMPLES_PER_CYCLE} in all)"
            ),
            Infeasible::Unreachable {
                leg,
                sample,
                point: [x, y, z],
                cause,
            } => {
                write!(
                    f,
                    "leg {leg}, sample {sample}: foot point ({x:.5}, {y:.5}, {z:.5}) m "
                )?;
                match cause {
                    InfeasibleCause::OutOfReach { distance } => {
                        write!(f, "is out of reach ({distance:.5} m from the femur joint)")
                    }
                    InfeasibleCause::TooClose { distance } => {
                        write!(f, "is too close to the femur joint ({distance:.5} m)")
                    }
                    InfeasibleCause::InsideCoxa { radius } => {
                        write!(f, "is inside the coxa ({radius:.5} m from the coxa axis)")
                    }
                    InfeasibleCause::NotANumber => write!(f, "is not a number"),
                    InfeasibleCause::Mismatch { error } => {
                        write!(f, "is missed by the IK by {error:.2e} m")
                    }
                }
            }
        }
    }
}

impl std::error::Error for Infeasible {}

/// One leg's cycle: foot points in the leg frame and clamped joint targets.
#[derive(Clone, Debug, PartialEq)]
pub struct LegTable {
    /// The foot point of each sample, m.
    pub foot: Vec<Point>,
    /// The joint targets of each sample, rad, within the joint limits.
    pub targets: Vec<JointAngles>,
    /// Whether each sample belongs to the support phase.
    pub support: Vec<bool>,
}

/// The whole gait: what every joint is told at every step of the cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitTable {
    /// One table per leg, leg 1 first.
    pub legs: [LegTable; LEG_COUNT],
}

/// Turns genomes into gait tables for one robot.
#[derive(Clone, Debug)]
pub struct GaitController {
    lengths: LegLengths,
    mount_yaw: [f64; LEG_COUNT],
    mount_z: f64,
    limits: [JointLimits; 3],
}

impl GaitController {
    /// A controller for `model`'s geometry and joint limits.
    pub fn new(model: &RobotModel) -> GaitController {
        GaitController {
            lengths: model.lengths,
            mount_yaw: std::array::from_fn(|i| model.legs[i].mount_yaw),
            mount_z: model.legs[0].mount_xyz[2],
            limits: JointKind::ALL.map(|kind| model.limits(kind)),
        }
    }

    /// Builds the tables of `genome`, or says why it is infeasible (the first bad leg and sample).
    pub fn build(&self, genome: &Genome) -> Result<GaitTable, Infeasible> {
        let params = genome.decode();
        let mut legs = Vec::with_capacity(LEG_COUNT);
        for leg in 0..LEG_COUNT {
            legs.push(self.leg_table(&params, leg)?);
        }
        Ok(GaitTable {
            legs: legs.try_into().expect("exactly LEG_COUNT legs"),
        })
    }

    fn leg_table(&self, params: &GaitParams, leg: usize) -> Result<LegTable, Infeasible> {
        let p = params.legs[leg];
        let number = leg + 1;
        let support = (SAMPLES_PER_CYCLE as f64 * p.beta).round_ties_even() as usize;
        let swing = (SAMPLES_PER_CYCLE as f64 * (1.0 - p.beta)).round_ties_even() as usize;
        if swing == 0 || support + swing != SAMPLES_PER_CYCLE {
            return Err(Infeasible::DutyFactorEdge {
                leg: number,
                beta: p.beta,
                support,
                swing,
            });
        }
        let shift =
            (SAMPLES_PER_CYCLE as f64 * p.phi).round_ties_even() as usize % SAMPLES_PER_CYCLE;

        let ground = -params.h - self.mount_z;
        let stride = params.v * p.beta * CYCLE_PERIOD;
        let (sin_t, cos_t) = p.theta.sin_cos();
        let apex = [p.r * cos_t, p.r * sin_t, ground + p.s];
        let (uy, ux) = (CRAB_ANGLE - self.mount_yaw[leg]).sin_cos();
        let half = stride / 2.0;
        let touch_down = [apex[0] + half * ux, apex[1] + half * uy, ground];
        let lift_off = [apex[0] - half * ux, apex[1] - half * uy, ground];

        let mut cycle = Vec::with_capacity(SAMPLES_PER_CYCLE);
        cycle.extend((0..support).map(|k| {
            let f = if support == 1 {
                0.0
            } else {
                k as f64 / (support - 1) as f64
            };
            lerp(touch_down, lift_off, f)
        }));
        let poly = SwingPolynomial::new(lift_off, apex, touch_down, swing as f64 * CONTROL_DT);
        cycle.extend((0..swing).map(|k| {
            let t = if swing == 1 {
                0.0
            } else {
                k as f64 * poly.duration / (swing - 1) as f64
            };
            poly.at(t)
        }));

        let mut table = LegTable {
            foot: vec![[0.0; 3]; SAMPLES_PER_CYCLE],
            targets: vec![[0.0; 3]; SAMPLES_PER_CYCLE],
            support: vec![false; SAMPLES_PER_CYCLE],
        };
        for (u, point) in cycle.into_iter().enumerate() {
            let sample = (u + shift) % SAMPLES_PER_CYCLE;
            let q = self.reach(point).map_err(|cause| Infeasible::Unreachable {
                leg: number,
                sample,
                point,
                cause,
            })?;
            table.foot[sample] = point;
            table.targets[sample] = std::array::from_fn(|j| self.limits[j].clamp(q[j]));
            table.support[sample] = u < support;
        }
        Ok(table)
    }

    /// The joint angles that put the foot at `p`, or why none do.
    fn reach(&self, p: Point) -> Result<JointAngles, InfeasibleCause> {
        let q = inverse(&self.lengths, p);
        let back = forward(&self.lengths, q);
        if same_point(back, p) {
            return Ok(q);
        }
        let LegLengths { l1, l2, l3 } = self.lengths;
        if p.iter().any(|c| !c.is_finite()) {
            return Err(InfeasibleCause::NotANumber);
        }
        let radius = p[0].hypot(p[1]);
        let distance = (radius - l1).hypot(p[2]);
        Err(if radius < l1 {
            InfeasibleCause::InsideCoxa { radius }
        } else if distance > l2 + l3 {
            InfeasibleCause::OutOfReach { distance }
        } else if distance < (l3 - l2).abs() {
            InfeasibleCause::TooClose { distance }
        } else {
            let error = back
                .iter()
                .zip(p)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            InfeasibleCause::Mismatch { error }
        })
    }
}

fn lerp(a: Point, b: Point, f: f64) -> Point {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * f)
}

/// p(t) = B + a3 t^3 + a4 t^4 + a5 t^5 + a6 t^6: leaves B and lands on A with zero velocity and
/// acceleration, passing the apex M at half time.
#[derive(Clone, Copy, Debug)]
pub struct SwingPolynomial {
    start: Point,
    coefficients: [Point; 4],
    /// Swing duration t_f, s.
    pub duration: f64,
}

impl SwingPolynomial {
    /// The polynomial from lift-off `b` through apex `m` to touch-down `a` in `duration` seconds.
    pub fn new(b: Point, m: Point, a: Point, duration: f64) -> SwingPolynomial {
        let tf = duration;
        let dv: Point = std::array::from_fn(|i| m[i] - b[i]);
        let de: Point = std::array::from_fn(|i| a[i] - b[i]);
        let a3 = std::array::from_fn(|i| 2.0 / tf.powi(3) * (32.0 * dv[i] - 11.0 * de[i]));
        let a4 = std::array::from_fn(|i| -3.0 / tf.powi(4) * (64.0 * dv[i] - 27.0 * de[i]));
        let a5 = std::array::from_fn(|i| 3.0 / tf.powi(5) * (64.0 * dv[i] - 30.0 * de[i]));
        let a6 = std::array::from_fn(|i| -32.0 / tf.powi(6) * (2.0 * dv[i] - de[i]));
        SwingPolynomial {
            start: b,
            coefficients: [a3, a4, a5, a6],
            duration,
        }
    }

    /// Position at time `t` after lift-off.
    pub fn at(&self, t: f64) -> Point {
        let [a3, a4, a5, a6] = self.coefficients;
        std::array::from_fn(|i| {
            self.start[i] + t.powi(3) * (a3[i] + t * (a4[i] + t * (a5[i] + t * a6[i])))
        })
    }

    /// Velocity and acceleration at time `t`.
    pub fn derivatives(&self, t: f64) -> (Point, Point) {
        let [a3, a4, a5, a6] = self.coefficients;
        let vel = std::array::from_fn(|i| {
            t * t * (3.0 * a3[i] + t * (4.0 * a4[i] + t * (5.0 * a5[i] + t * 6.0 * a6[i])))
        });
        let acc = std::array::from_fn(|i| {
            t * (6.0 * a3[i] + t * (12.0 * a4[i] + t * (20.0 * a5[i] + t * 30.0 * a6[i])))
        });
        (vel, acc)
    }
}

impl GaitTable {
    /// Writes the table as CSV: one row per leg and sample, foot point in the leg frame and the
    /// joint targets sent to the servos.
    pub fn write_csv(&self, mut out: impl Write) -> io::Result<()> {
        writeln!(
            out,
            "leg,sample,time_s,phase,foot_x_m,foot_y_m,foot_z_m,coxa_rad,femur_rad,tibia_rad"
        )?;
        for (leg, table) in self.legs.iter().enumerate() {
            for sample in 0..SAMPLES_PER_CYCLE {
                let [x, y, z] = table.foot[sample];
                let [q1, q2, q3] = table.targets[sample];
                let phase = if table.support[sample] {
                    "support"
                } else {
                    "swing"
                };
                let time = sample as f64 * CONTROL_DT;
                writeln!(
                    out,
                    "{},{sample},{time:.6},{phase},{x:.6},{y:.6},{z:.6},{q1:.6},{q2:.6},{q3:.6}",
                    leg + 1
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hexapod::gaits::ReferenceGait;
    use crate::hexapod::genome::GENOME_LEN;

    fn controller() -> GaitController {
        GaitController::new(&RobotModel::embedded().unwrap())
    }

    fn close(a: Point, b: Point, tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn swing_polynomial_meets_its_seven_conditions() {
        let (b, m, a) = (
            [0.1, 0.02, -0.12],
            [0.15, -0.01, -0.07],
            [0.2, -0.04, -0.12],
        );
        let poly = SwingPolynomial::new(b, m, a, 0.5);
        assert!(close(poly.at(0.0), b, 1e-15));
        assert!(close(poly.at(0.25), m, 1e-12));
        assert!(close(poly.at(0.5), a, 1e-12));
        for t in [0.0, 0.5] {
            let (vel, acc) = poly.derivatives(t);
            assert!(close(vel, [0.0; 3], 1e-11), "velocity at {t}: {vel:?}");
            assert!(close(acc, [0.0; 3], 1e-9), "acceleration at {t}: {acc:?}");
        }
        // The derivatives are those of `at`, not a separate formula that could drift from it.
        let h = 1e-6;
        let (vel, _) = poly.derivatives(0.2);
        let (p1, p0) = (poly.at(0.2 + h), poly.at(0.2 - h));
        assert!(close(
            vel,
            std::array::from_fn(|i| (p1[i] - p0[i]) / (2.0 * h)),
            1e-6
        ));
    }

    #[test]
    fn tripod_matches_the_spec_test_vector() {
        let table = controller().build(&ReferenceGait::Tripod.genome()).unwrap();
        assert!(
            close(table.legs[0].foot[0], [0.08505, 0.0375, -0.126], 1e-5),
            "{:?}",
            table.legs[0].foot[0]
        );
        assert!(close(
            table.legs[0].targets[0],
            [0.41528, 0.07626, -2.07989],
            1e-5
        ));
    }

    #[test]
    fn tripod_tables_have_the_expected_shape() {
        let table = controller().build(&ReferenceGait::Tripod.genome()).unwrap();
        for (leg, t) in table.legs.iter().enumerate() {
            assert_eq!(
                t.support.iter().filter(|&&s| s).count(),
                120,
                "leg {}",
                leg + 1
            );
            // Legs 1, 3, 5 start in swing (phase 0.5), legs 2, 4, 6 in support.
            assert_eq!(t.support[0], leg % 2 == 1, "leg {}", leg + 1);
            // Support points lie on the ground line z = -h + 0.014.
            for (foot, &s) in t.foot.iter().zip(&t.support) {
                if s {
                    assert!((foot[2] + 0.126).abs() < 1e-12);
                } else {
                    assert!(foot[2] >= -0.126 - 1e-12 && foot[2] <= -0.076 + 1e-12);
                }
            }
            // The swing apex is 5 cm above the ground.
            let top = t.foot.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
            assert!((top + 0.076).abs() < 1e-3, "leg {} apex {top}", leg + 1);
        }
        // The support line of every leg runs along the crab angle in the base frame.
        let leg2 = &table.legs[1];
        let first = leg2.support.iter().position(|&s| s).unwrap();
        let (a, b) = (leg2.foot[first], leg2.foot[first + 119]);
        let yaw = PI / 3.0;
        let dir = (b[1] - a[1]).atan2(b[0] - a[0]) + yaw;
        assert!(
            ((dir - (CRAB_ANGLE + PI)).rem_euclid(2.0 * PI))
                .min((CRAB_ANGLE + PI - dir).rem_euclid(2.0 * PI))
                < 1e-9
        );
        assert!(
            ((a[0] - b[0]).hypot(a[1] - b[1]) - 0.15).abs() < 1e-12,
            "stride 0.15 m"
        );
    }

    #[test]
    fn named_gaits_are_feasible() {
        for gait in ReferenceGait::ALL {
            controller()
                .build(&gait.genome())
                .unwrap_or_else(|e| panic!("{gait:?}: {e}"));
        }
    }

    fn tripod_with(edit: impl Fn(&mut GaitParams)) -> Genome {
        let mut params = ReferenceGait::Tripod.params();
        edit(&mut params);
        Genome::encode(&params).unwrap()
    }

    #[test]
    fn each_cause_is_reported_with_leg_and_sample() {
        let c = controller();
        // Leg 3 reaches 0.28 m out: beyond femur + tibia.
        let far = c.build(&tripod_with(|p| p.legs[2].r = 0.28)).unwrap_err();
        assert!(
            matches!(
                far,
                Infeasible::Unreachable {
                    leg: 3,
                    cause: InfeasibleCause::OutOfReach { .. },
                    ..
                }
            ),
            "{far}"
        );
        assert!(far.to_string().contains("is out of reach"), "{far}");
        // Leg 2's support foot 1 cm outside the coxa end: closer than |l3 - l2| to the femur joint.
        let near = c
            .build(&tripod_with(|p| {
                p.legs[1].r = 0.0635;
                p.v = 0.0;
                p.h = 0.014;
            }))
            .unwrap_err();
        assert!(
            matches!(
                near,
                Infeasible::Unreachable {
                    leg: 2,
                    cause: InfeasibleCause::TooClose { .. },
                    ..
                }
            ),
            "{near}"
        );
        // Leg 5's foot on the coxa axis.
        let inside = c
            .build(&tripod_with(|p| {
                p.legs[4].r = 0.0;
                p.v = 0.0;
            }))
            .unwrap_err();
        assert!(
            matches!(
                inside,
                Infeasible::Unreachable {
                    leg: 5,
                    cause: InfeasibleCause::InsideCoxa { .. },
                    ..
                }
            ),
            "{inside}"
        );
        assert!(inside.to_string().contains("inside the coxa"));
        // Leg 6's duty factor 1: no swing samples.
        let edge = c.build(&tripod_with(|p| p.legs[5].beta = 1.0)).unwrap_err();
        assert_eq!(
            edge,
            Infeasible::DutyFactorEdge {
                leg: 6,
                beta: 1.0,
                support: 240,
                swing: 0
            }
        );
    }

    #[test]
    fn the_reported_sample_is_the_first_unreachable_one_in_table_order() {
        // With phase 0.5 the unrotated sample u sits at table sample (u + 120) mod 240.
        let genome = tripod_with(|p| p.legs[0].r = 0.25);
        let Err(Infeasible::Unreachable {
            leg, sample, point, ..
        }) = controller().build(&genome)
        else {
            panic!("r = 0.25 m must be out of reach on the outer end of the stride");
        };
        assert_eq!(leg, 1);
        // The touch-down end (unrotated sample 0) is the far one for leg 1: table sample 120.
        assert_eq!(sample, 120);
        assert!((point[2] + 0.126).abs() < 1e-12);
    }

    #[test]
    fn a_nan_trajectory_names_not_a_number() {
        // Decoding cannot make NaN from a valid genome; the reach check must still refuse one.
        let c = controller();
        assert_eq!(
            c.reach([f64::NAN, 0.1, -0.1]),
            Err(InfeasibleCause::NotANumber)
        );
        let err = Infeasible::Unreachable {
            leg: 2,
            sample: 7,
            point: [f64::NAN, 0.1, -0.1],
            cause: InfeasibleCause::NotANumber,
        };
        assert_eq!(
            err.to_string(),
            "leg 2, sample 7: foot point (NaN, 0.10000, -0.10000) m is not a number"
        );
    }

    #[test]
    fn targets_are_clamped_to_the_joint_limits() {
        // theta 100 deg puts the coxa target beyond its 1.745 rad limit on part of the stride.
        let genome = tripod_with(|p| p.legs[0].theta = 1.745);
        let table = controller().build(&genome).unwrap();
        let coxa: Vec<f64> = table.legs[0].targets.iter().map(|q| q[0]).collect();
        assert!(coxa.iter().all(|&q| q <= 1.745));
        assert!(coxa.contains(&1.745), "some target must have been clamped");
    }

    #[test]
    fn phase_rotates_the_table() {
        let c = controller();
        let base = c.build(&tripod_with(|p| p.legs[1].phi = 0.0)).unwrap();
        let shifted = c.build(&tripod_with(|p| p.legs[1].phi = 0.25)).unwrap();
        for k in 0..SAMPLES_PER_CYCLE {
            assert_eq!(
                shifted.legs[1].foot[(k + 60) % SAMPLES_PER_CYCLE],
                base.legs[1].foot[k]
            );
        }
    }

    #[test]
    fn csv_has_one_row_per_leg_and_sample() {
        let table = controller().build(&ReferenceGait::Tripod.genome()).unwrap();
        let mut out = Vec::new();
        table.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text.lines().count(), 1 + LEG_COUNT * SAMPLES_PER_CYCLE);
        assert!(text
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("1,0,0.000000,swing,0.085048,0.037500,-0.126000,0.415"));
        assert_eq!(GENOME_LEN, 32);
    }
}
