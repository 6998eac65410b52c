//! The map-building collision rule on the reference's shapes. The reference simulator
//! (PyBullet) collides each link as the convex hull of its mesh, with a 1-mm margin around it,
//! and reports a contact of a link once its margin comes nearer another's than the smaller of
//! their two contact-breaking thresholds (Bullet's: 0.02 times the radius of the sphere that
//! bounds the link, taken about its centre of mass in its principal axes of inertia), or the
//! ground nearer than its own. A bred genome that ends its walk on such a contact there must
//! end it here too, so map building watches those hulls at those distances ([`HullWatch`]);
//! the solid primitives of the URDF carry the feet and every force.

use super::parts::Part;
use super::settings::SimSettings;
use super::support::SupportHull;
use crate::hexapod::robot::{JointKind, RobotModel};
use rapier3d::na::Matrix3;
use rapier3d::parry::query;
use rapier3d::parry::shape::{ConvexPolyhedron, SupportMap};
use rapier3d::prelude::*;
use std::sync::Arc;

/// The hull vertices, `link x y z` a line (written by `tools/reference/collision_hulls.py`).
const HULLS: &str = include_str!("../../robot/hulls.txt");

/// The links whose hulls the file holds, in the kinds a part can be.
const KINDS: [&str; 4] = ["base", "coxa", "femur", "tibia"];

/// One link kind's hull: the shape, its bounding box, and the link's mass distribution that
/// its reach is computed from.
#[derive(Clone, Debug)]
struct LinkHull {
    shape: SupportHull,
    /// Centre and half extents of the hull's bounding box in the link frame, m.
    centre: Vector,
    half_extents: Vector,
    /// The link's centre of mass, m, and principal axes of inertia (the columns).
    com: [f64; 3],
    axes: Matrix3<f64>,
}

/// A triangle mesh: vertices, and triangles as indices into them.
pub type TriangleMesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// The hull of every link kind, built once per simulator and shared by its worlds.
#[derive(Clone, Debug)]
pub struct Hulls {
    /// base, coxa, femur, tibia.
    links: [LinkHull; 4],
}

impl Hulls {
    /// The embedded hulls, on `model`'s links (their centres of mass and inertias).
    pub fn new(model: &RobotModel) -> Hulls {
        let leg = &model.legs[0].links;
        let specs = [&model.base, &leg[0], &leg[1], &leg[2]];
        let links = std::array::from_fn(|i| {
            let kind = KINDS[i];
            let points: Vec<Vector> = HULLS
                .lines()
                .filter_map(|line| line.strip_prefix(kind)?.strip_prefix(' '))
                .map(|xyz| {
                    let v: Vec<f32> = xyz
                        .split_whitespace()
                        .map(|n| n.parse().expect("the embedded hulls are numbers"))
                        .collect();
                    Vector::new(v[0], v[1], v[2])
                })
                .collect();
            let low = points.iter().fold(Vector::MAX, |m, p| m.min(*p));
            let high = points.iter().fold(Vector::MIN, |m, p| m.max(*p));
            let [ixx, ixy, ixz, iyy, iyz, izz] = specs[i].inertia;
            let inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            LinkHull {
                shape: SupportHull::new(
                    ConvexPolyhedron::from_convex_hull(&points)
                        .expect("the embedded hulls are 3-D"),
                ),
                centre: 0.5 * (low + high),
                half_extents: 0.5 * (high - low),
                com: specs[i].com,
                axes: inertia.symmetric_eigen().eigenvectors,
            }
        });
        Hulls { links }
    }

    /// The hull of `part` as a triangle mesh in its link's frame (vertices, and triangles as
    /// indices into them): what a replay draws as the link's shape.
    pub fn triangles(&self, part: Part) -> TriangleMesh {
        let (vertices, triangles) = self.links[Self::kind(part)].shape.hull().to_trimesh();
        (vertices.iter().map(|v| v.to_array()).collect(), triangles)
    }

    /// The kind of a robot part (an index into `links`).
    fn kind(part: Part) -> usize {
        match part {
            Part::Ground => unreachable!("the ground has no hull"),
            Part::Base => 0,
            Part::Leg { link, .. } => 1 + link as usize,
        }
    }

    /// How near, outside its margin, another hull (or the ground) may come to a hull of this
    /// kind before the reference reports their contact, if this one's reach is the smaller, m:
    /// Bullet's contact-breaking threshold, `breaking_threshold_factor` times the link's
    /// angular motion disc (the distance from its centre of mass to the centre of its bounding
    /// box, plus that box's half diagonal). Bullet boxes the hull grown by the margin twice
    /// (once by the hull, once by its box) in the mesh frame, turns that box into the principal
    /// axes of inertia, boxes it again and grows it by the compound shape's margin.
    fn reach(&self, kind: usize, settings: &SimSettings) -> Real {
        let hull = &self.links[kind];
        let margin = settings.hull_margin as f64;
        let grown = hull
            .half_extents
            .to_array()
            .map(|e| e as f64 + 2.0 * margin);
        let mut half_diagonal = 0.0;
        for row in 0..3 {
            let extent: f64 = (0..3).map(|a| hull.axes[(a, row)].abs() * grown[a]).sum();
            half_diagonal += (extent + margin).powi(2);
        }
        let centre = hull.centre.to_array();
        let offset: f64 = (0..3)
            .map(|a| (centre[a] as f64 - hull.com[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        (settings.breaking_threshold_factor * (offset + half_diagonal.sqrt())) as Real
    }
}

/// The pairs one world's map-building rule watches: every robot pair of spec 1.5 (not parent
/// and child, not body and femur) and every link but the tibias against the ground, each with
/// the separation of their hulls at which the reference reports the contact.
pub struct HullWatch {
    hulls: Arc<Hulls>,
    /// Each link's part and hull kind, in the order of the poses [`HullWatch::contact`] takes.
    links: Vec<(Part, usize)>,
    /// The watched pairs of links.
    pairs: Vec<WatchedPair>,
    /// A link and the height of its hull above the ground at which it touches.
    ground: Vec<(usize, Real)>,
    /// Each hull's bounding box in the world at the poses of the last check: centre, extent.
    boxes: Vec<(Vector, Vector)>,
}

/// Two watched links and the separation of their hulls at which they touch.
struct WatchedPair {
    links: (usize, usize),
    touching: Real,
}

impl HullWatch {
    /// The watch over links of these parts (the world's links, in its order).
    pub fn new(hulls: Arc<Hulls>, parts: &[Part], settings: &SimSettings) -> HullWatch {
        let links: Vec<(Part, usize)> = parts.iter().map(|&p| (p, Hulls::kind(p))).collect();
        let margin = settings.hull_margin;
        let reach: Vec<Real> = (0..KINDS.len()).map(|k| hulls.reach(k, settings)).collect();
        let mut pairs = Vec::new();
        for (i, &(a, ka)) in links.iter().enumerate() {
            for (j, &(b, kb)) in links.iter().enumerate().skip(i + 1) {
                if watched(a, b) {
                    pairs.push(WatchedPair {
                        links: (i, j),
                        touching: 2.0 * margin + reach[ka].min(reach[kb]),
                    });
                }
            }
        }
        let ground = links
            .iter()
            .enumerate()
            .filter(|(_, (part, _))| !is_tibia(*part))
            .map(|(i, &(_, k))| (i, margin + reach[k]))
            .collect();
        HullWatch {
            boxes: Vec::with_capacity(links.len()),
            hulls,
            links,
            pairs,
            ground,
        }
    }

    /// The first watched pair in contact with the links at `poses`: a part and the ground, or
    /// two parts.
    pub fn contact(&mut self, poses: &[Pose]) -> Option<(Part, Part)> {
        let hulls = &self.hulls;
        // Each hull's bounding box in the world, from its local box: a cheap test first.
        self.boxes.clear();
        self.boxes
            .extend(self.links.iter().zip(poses).map(|(&(_, k), pose)| {
                let hull = &hulls.links[k];
                let extent = [Vector::X, Vector::Y, Vector::Z]
                    .iter()
                    .zip(hull.half_extents.to_array())
                    .map(|(axis, e)| pose.transform_vector(*axis).abs() * e)
                    .fold(Vector::ZERO, |sum, v| sum + v);
                (pose.transform_point(hull.centre), extent)
            }));
        for &(i, height) in &self.ground {
            let (centre, extent) = self.boxes[i];
            if centre.z - extent.z > height {
                continue;
            }
            let down = poses[i].rotation.inverse() * -Vector::Z;
            let hull = &hulls.links[self.links[i].1].shape;
            if poses[i].transform_point(hull.local_support_point(down)).z <= height {
                return Some((self.links[i].0, Part::Ground));
            }
        }
        for pair in &self.pairs {
            let (i, j) = pair.links;
            let ((ci, ei), (cj, ej)) = (self.boxes[i], self.boxes[j]);
            if ((ci - cj).abs() - ei - ej).max_element() > pair.touching {
                continue;
            }
            let (hi, hj) = (&hulls.links[self.links[i].1], &hulls.links[self.links[j].1]);
            // What `query::distance` computes for two convex polyhedra, with the faster support.
            let apart = query::details::distance_support_map_support_map(
                &poses[i].inv_mul(&poses[j]),
                &hi.shape,
                &hj.shape,
            );
            if apart <= pair.touching {
                return Some((self.links[i].0, self.links[j].0));
            }
        }
        None
    }
}

fn is_tibia(part: Part) -> bool {
    matches!(
        part,
        Part::Leg {
            link: JointKind::Tibia,
            ..
        }
    )
}

/// Whether spec 1.5 lets two robot parts collide: not a parent and its child, not the body and
/// a femur.
fn watched(a: Part, b: Part) -> bool {
    match (a, b) {
        (Part::Base, Part::Leg { link, .. }) | (Part::Leg { link, .. }, Part::Base) => {
            link == JointKind::Tibia
        }
        (Part::Leg { leg: la, link: ka }, Part::Leg { leg: lb, link: kb }) => {
            la != lb || (ka as usize).abs_diff(kb as usize) > 1
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_links_reach_is_the_threshold_the_reference_reports_contacts_at() {
        // The separations (beyond the margins) at which PyBullet starts reporting a contact
        // between two links of the paper's robot, found by bisection on a joint angle
        // (tools/reference/contact_thresholds.py): coxa 1.7932 mm, femur 1.6821, tibia 2.5940.
        // The body's is larger than the tibia's (a body-tibia pair was once seen at 2.5940 mm).
        let model = RobotModel::embedded().unwrap();
        let hulls = Hulls::new(&model);
        let leg = |link| Part::Leg { leg: 1, link };
        let mm = |part| hulls.reach(Hulls::kind(part), &SimSettings::default()) as f64 * 1000.0;
        for (part, expected) in [
            (leg(JointKind::Coxa), 1.7932),
            (leg(JointKind::Femur), 1.6821),
            (leg(JointKind::Tibia), 2.5940),
        ] {
            let got = mm(part);
            assert!(
                (got - expected).abs() < 0.002,
                "{}: {got:.4} mm, reference {expected}",
                part.describe()
            );
        }
        assert!(mm(Part::Base) > mm(leg(JointKind::Tibia)));
    }

    #[test]
    fn the_watched_pairs_are_those_spec_1_5_lets_collide() {
        let leg = |leg, link| Part::Leg { leg, link };
        assert!(watched(Part::Base, leg(3, JointKind::Tibia)));
        assert!(!watched(Part::Base, leg(3, JointKind::Femur)));
        assert!(!watched(leg(2, JointKind::Coxa), Part::Base));
        assert!(watched(leg(2, JointKind::Coxa), leg(2, JointKind::Tibia)));
        assert!(!watched(leg(2, JointKind::Coxa), leg(2, JointKind::Femur)));
        assert!(!watched(leg(2, JointKind::Femur), leg(2, JointKind::Tibia)));
        assert!(watched(leg(2, JointKind::Femur), leg(3, JointKind::Femur)));
        let mut parts = vec![Part::Base];
        for l in 1..=6 {
            parts.extend(JointKind::ALL.map(|k| leg(l, k)));
        }
        let model = RobotModel::embedded().unwrap();
        let settings = SimSettings::default();
        let watch = HullWatch::new(Arc::new(Hulls::new(&model)), &parts, &settings);
        // 6 body-tibia, 6 coxa-tibia, 9 pairs for each of the 15 pairs of legs.
        assert_eq!(watch.pairs.len(), 6 + 6 + 15 * 9);
        assert_eq!(watch.ground.len(), 1 + 6 * 2);
    }

    #[test]
    fn support_hulls_give_the_vertex_parrys_scan_gives() {
        // Every support point the contact rule asks for must be the one parry's scan of all the
        // vertices returns, bit for bit, ties (face normals, axes) and odd directions included.
        use rand::{Rng, SeedableRng};
        let hulls = Hulls::new(&RobotModel::embedded().unwrap());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for link in &hulls.links {
            let (fast, hull) = (&link.shape, link.shape.hull());
            let mut dirs: Vec<Vector> = (0..20_000)
                .map(|_| {
                    Vector::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                })
                .collect();
            let steps = [-1.0, -0.5, 0.0, 0.5, 1.0];
            for x in steps {
                for y in steps {
                    for z in steps {
                        dirs.push(Vector::new(x, y, z));
                    }
                }
            }
            dirs.extend(hull.faces().iter().map(|f| f.normal));
            dirs.extend(hull.points().iter().copied());
            let scaled: Vec<Vector> = dirs
                .iter()
                .flat_map(|&d| [1e-25, 1e-12, 1e6, 1e12, 1e30].map(|k| d * k))
                .collect();
            dirs.extend(scaled);
            dirs.extend([
                Vector::NAN,
                Vector::INFINITY,
                Vector::new(1.0, Real::NAN, 0.0),
            ]);
            for dir in dirs {
                let (got, want) = (fast.local_support_point(dir), hull.local_support_point(dir));
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    want.to_array().map(f32::to_bits),
                    "along {dir}"
                );
                // The scan a CPU without AVX runs, where this one runs the AVX build.
                if dir.is_finite() && dir.abs().max_element() < 1e15 {
                    let portable = hull.points()[fast.scan(dir)];
                    assert_eq!(
                        portable.to_array().map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "along {dir}, without AVX"
                    );
                }
            }
        }
    }
}
