//! Support points of a link's hull, found the way parry finds them but faster. The map-building
//! contact rule asks parry's GJK for the distance between two hulls thousands of times a walk,
//! and each GJK iteration asks each hull for its vertex farthest along a direction: parry scans
//! the vertices one by one (233 for a tibia), about a sixth of a bred genome's evaluation. Here
//! the vertices are stored coordinate by coordinate, so the scan for the largest dot product
//! runs eight vertices at a time (one instruction for eight on a CPU with AVX, found at run
//! time), and a second pass, comparing eight at once, returns the first vertex that reaches it.
//! Each dot product is computed with the operations of parry's (glam's `dot`), so the vertex
//! returned is parry's: the largest dot product, the first such vertex in the hull's order.
//! Every distance, and every bit of every evaluation, is what it was.

use rapier3d::parry::math::{Real, Vector};
use rapier3d::parry::shape::{ConvexPolyhedron, SupportMap};

/// Vertices a step of the first pass: the f32 lanes of a 256-bit vector.
const LANES: usize = 8;

/// A hull with its vertices also laid out for fast support queries.
#[derive(Clone, Debug)]
pub struct SupportHull {
    hull: ConvexPolyhedron,
    /// The vertices' x, y and z, [`LANES`] vertices an entry, the last entry padded with copies
    /// of the first vertex (which change no maximum, and come after it).
    xs: Vec<[Real; LANES]>,
    ys: Vec<[Real; LANES]>,
    zs: Vec<[Real; LANES]>,
}

impl SupportHull {
    /// `hull`, with its vertices laid out by coordinate.
    pub fn new(hull: ConvexPolyhedron) -> SupportHull {
        let points = hull.points();
        let coordinate = |c: usize| -> Vec<[Real; LANES]> {
            (0..points.len().div_ceil(LANES))
                .map(|chunk| {
                    std::array::from_fn(|k| points.get(chunk * LANES + k).unwrap_or(&points[0])[c])
                })
                .collect()
        };
        SupportHull {
            xs: coordinate(0),
            ys: coordinate(1),
            zs: coordinate(2),
            hull,
        }
    }

    /// The hull itself.
    pub fn hull(&self) -> &ConvexPolyhedron {
        &self.hull
    }

    /// The index of the first vertex with the largest dot product with `dir`. A direction whose
    /// dot products could overflow or be NaN goes to parry's own scan, which defines the answer.
    fn support_index(&self, dir: Vector) -> usize {
        if !(dir.is_finite() && dir.abs().max_element() < 1e15) {
            return rapier3d::parry::utils::point_cloud_support_point_id(dir, self.hull.points());
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: this CPU has AVX (checked just above), the one condition of calling it.
            return unsafe { self.scan_avx(dir) };
        }
        self.scan(dir)
    }

    /// [`Self::scan`] compiled for AVX: eight lanes an instruction instead of four. The same
    /// additions and multiplications, rounded the same (AVX brings no fused multiply-add), so
    /// the same vertex.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn scan_avx(&self, dir: Vector) -> usize {
        self.scan(dir)
    }

    /// The scan itself, for a finite direction: what a CPU without AVX runs, and what the
    /// tests compare beside the AVX build.
    #[inline(always)]
    pub(super) fn scan(&self, dir: Vector) -> usize {
        let chunks = || self.xs.iter().zip(&self.ys).zip(&self.zs);
        // glam's `dot`, term for term.
        let dot = |x: Real, y: Real, z: Real| (x * dir.x) + (y * dir.y) + (z * dir.z);
        let mut lanes = [Real::NEG_INFINITY; LANES];
        for ((x, y), z) in chunks() {
            for k in 0..LANES {
                let d = dot(x[k], y[k], z[k]);
                if d > lanes[k] {
                    lanes[k] = d;
                }
            }
        }
        let top = lanes.iter().fold(Real::NEG_INFINITY, |m, &d| m.max(d));
        for (chunk, ((x, y), z)) in chunks().enumerate() {
            // All eight compared at once, the lowest lane that reaches the top first.
            let reached = (0..LANES).fold(0u32, |bits, k| {
                bits | (u32::from(dot(x[k], y[k], z[k]) == top) << k)
            });
            if reached != 0 {
                return chunk * LANES + reached.trailing_zeros() as usize;
            }
        }
        unreachable!("the largest dot product is some vertex's")
    }
}

impl SupportMap for SupportHull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.hull.points()[self.support_index(dir)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_padding_never_wins_and_ties_go_to_the_first_vertex() {
        // A square pyramid: five vertices, so three padding copies of the first in its entry.
        let points = [
            Vector::new(0.0, 0.0, 0.1),
            Vector::new(0.05, 0.05, 0.0),
            Vector::new(-0.05, 0.05, 0.0),
            Vector::new(-0.05, -0.05, 0.0),
            Vector::new(0.05, -0.05, 0.0),
        ];
        let fast = SupportHull::new(ConvexPolyhedron::from_convex_hull(&points).unwrap());
        let hull = fast.hull();
        assert_eq!(hull.points().len(), 5);
        let apex = hull.points().iter().position(|p| p.z > 0.0).unwrap();
        assert_eq!(fast.support_index(Vector::Z), apex);
        // Along -z four vertices tie; along +x two do: parry's scan keeps the first of them.
        // Along the first vertex's own position it wins, beside its padding copies.
        for dir in [
            -Vector::Z,
            Vector::X,
            -Vector::Y,
            Vector::new(1.0, 1.0, 0.0),
        ] {
            let first = rapier3d::parry::utils::point_cloud_support_point_id(dir, hull.points());
            assert_eq!(fast.support_index(dir), first, "along {dir}");
        }
    }
}
