//! Inverse and forward kinematics of one leg in its leg frame (origin at the coxa joint, x along
//! the mount direction, z up). Angles follow the URDF: positive femur and tibia angles lift.

use crate::hexapod::robot::LegLengths;

/// Joint angles of one leg: coxa, femur, tibia, rad.
pub type JointAngles = [f64; 3];
/// A point in a leg frame, m.
pub type Point = [f64; 3];

/// The closed-form IK of spec 2.2 (knee up; always returns numbers, possibly not a solution).
pub fn inverse(lengths: &LegLengths, p: Point) -> JointAngles {
    let LegLengths { l1, l2, l3 } = *lengths;
    let [x, y, z] = p;
    let theta1 = y.atan2(x);
    let (s1, c1) = theta1.sin_cos();
    let d = ((x - l1 * c1).powi(2) + (y - l1 * s1).powi(2)).sqrt();
    let c3 = (d * d + z * z - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
    let s3 = -(1.0 - c3 * c3).max(0.0).sqrt();
    let theta3 = s3.atan2(c3);
    let theta2 = z.atan2(d) - (l3 * s3).atan2(l2 + l3 * c3);
    [theta1, theta2, theta3]
}

/// The foot point of joint angles `q`.
pub fn forward(lengths: &LegLengths, q: JointAngles) -> Point {
    let LegLengths { l1, l2, l3 } = *lengths;
    let [t1, t2, t3] = q;
    let reach = l1 + l2 * t2.cos() + l3 * (t2 + t3).cos();
    [
        t1.cos() * reach,
        t1.sin() * reach,
        l2 * t2.sin() + l3 * (t2 + t3).sin(),
    ]
}

/// numpy's `allclose` with rtol 1e-5, atol 1e-8: the reference's reachability test.
pub fn same_point(a: Point, b: Point) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(x, y)| (x - y).abs() <= 1e-8 + 1e-5 * y.abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const LENGTHS: LegLengths = LegLengths {
        l1: 0.05317,
        l2: 0.10188,
        l3: 0.14735,
    };

    #[test]
    fn spec_test_vector() {
        let q = inverse(&LENGTHS, [0.08505, 0.0375, -0.126]);
        let expected = [0.41528, 0.07626, -2.07989];
        for (a, b) in q.iter().zip(expected) {
            assert!((a - b).abs() < 1e-5, "{q:?}");
        }
    }

    proptest! {
        /// Every configuration with the knee bent the IK's way (tibia angle in (-pi, 0)) and the
        /// foot outside the coxa radius is recovered exactly.
        #[test]
        fn fk_then_ik_recovers_the_angles(
            t1 in -3.0f64..3.0, t2 in -1.5f64..1.5, t3 in -3.1f64..-0.05,
        ) {
            let p = forward(&LENGTHS, [t1, t2, t3]);
            let reach = LENGTHS.l2 * t2.cos() + LENGTHS.l3 * (t2 + t3).cos();
            prop_assume!(reach > 1e-3);
            let q = inverse(&LENGTHS, p);
            for (a, b) in q.iter().zip([t1, t2, t3]) {
                prop_assert!((a - b).abs() < 1e-7, "{:?} vs {:?}", q, [t1, t2, t3]);
            }
        }

        /// Points in the reachable workspace (between |l3 - l2| and l2 + l3 of the femur joint,
        /// beyond l1 of the coxa axis) round-trip IK then FK.
        #[test]
        fn ik_then_fk_reaches_every_workspace_point(
            yaw in -3.1f64..3.1, reach in 0.047f64..0.2492, elevation in -1.5f64..1.5,
        ) {
            let d = reach * elevation.cos();
            prop_assume!(d > 1e-4);
            let radial = LENGTHS.l1 + d;
            let p = [radial * yaw.cos(), radial * yaw.sin(), reach * elevation.sin()];
            let back = forward(&LENGTHS, inverse(&LENGTHS, p));
            prop_assert!(same_point(back, p), "{:?} -> {:?}", p, back);
        }
    }
}
