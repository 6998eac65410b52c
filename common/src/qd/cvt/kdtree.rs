//! A static k-d tree over points of any dimension: nearest-neighbour queries in microseconds,
//! where a linear scan over 40,000 centroids would take tens of microseconds per descriptor.

/// Points stored flat (`dim` values each), indexed by a tree of median splits.
#[derive(Clone, Debug)]
pub struct KdTree {
    dim: usize,
    points: Vec<f64>,
    /// Point indices, permuted so every node covers a contiguous range.
    order: Vec<u32>,
    /// The points in `order`, one leaf after another, each leaf in blocks of [`LANES`] points
    /// (the last one padded with infinities), each block stored axis by axis (its points' first
    /// coordinates, then their second ones...): a block's distances are then computed together
    /// in registers from a few consecutive cache lines, each summed over the axes in order as
    /// [`squared_distance`] does.
    leaf_columns: Vec<f64>,
    /// The same columns rounded to `f32`: half the bytes, so a search's leaves stay in the
    /// cache, and twice the points per register. A search ranks points by these within a
    /// margin that bounds their rounding, then by their exact distance (see [`Probe`]).
    leaf_columns32: Vec<f32>,
    /// The largest magnitude of any point's coordinate on each axis, for that margin.
    largest: Vec<f64>,
    nodes: Vec<Node>,
}

#[derive(Clone, Copy, Debug)]
enum Node {
    Leaf {
        start: u32,
        end: u32,
        /// Where the leaf's columns begin in `leaf_columns`.
        columns: u32,
    },
    Split {
        axis: u32,
        value: f64,
        left: u32,
        right: u32,
    },
}

/// Points per leaf. In 6-D a search visits many leaves whatever their size; larger leaves mean
/// fewer nodes and longer runs of the column-wise distance loop. 32 was the fastest on the CVT
/// benchmark (the sizes tried and their times: docs/lab-notes.md, the CVT levers).
const LEAF_SIZE: usize = 32;

impl KdTree {
    /// Builds the tree over `points` (a flat array of `points.len() / dim` points).
    pub fn new(points: Vec<f64>, dim: usize) -> KdTree {
        assert!(
            dim > 0 && points.len() % dim == 0,
            "points must be a whole number of {dim}-D points"
        );
        let n = points.len() / dim;
        let mut tree = KdTree {
            dim,
            points,
            order: (0..n as u32).collect(),
            leaf_columns: Vec::new(),
            leaf_columns32: Vec::new(),
            largest: Vec::new(),
            nodes: Vec::new(),
        };
        if n > 0 {
            tree.build(0, n);
        }
        let mut leaf_columns = Vec::new();
        for node in &mut tree.nodes {
            if let Node::Leaf {
                start,
                end,
                columns,
            } = node
            {
                let (start, end) = (*start as usize, *end as usize);
                let stride = (end - start).next_multiple_of(LANES);
                *columns = u32::try_from(leaf_columns.len()).expect("fewer than 2^32 coordinates");
                leaf_columns.resize(leaf_columns.len() + stride * dim, f64::INFINITY);
                let leaf = &mut leaf_columns[*columns as usize..];
                for (j, &i) in tree.order[start..end].iter().enumerate() {
                    let point = &tree.points[i as usize * dim..(i as usize + 1) * dim];
                    let block = &mut leaf[(j / LANES) * dim * LANES..];
                    for (axis, &v) in point.iter().enumerate() {
                        block[axis * LANES + j % LANES] = v;
                    }
                }
            }
        }
        tree.leaf_columns32 = leaf_columns.iter().map(|&v| v as f32).collect();
        tree.leaf_columns = leaf_columns;
        tree.largest = (0..dim)
            .map(|axis| {
                let column = tree.points.iter().skip(axis).step_by(dim);
                column.fold(0.0, |m: f64, v| m.max(v.abs()))
            })
            .collect();
        tree
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Point `i` as a slice.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.points[i * self.dim..(i + 1) * self.dim]
    }

    fn build(&mut self, start: usize, end: usize) -> u32 {
        let id = self.nodes.len() as u32;
        if end - start <= LEAF_SIZE {
            self.nodes.push(Node::Leaf {
                start: start as u32,
                end: end as u32,
                columns: 0,
            });
            return id;
        }
        // Split the widest axis at the median.
        let axis = (0..self.dim)
            .map(|a| {
                let (lo, hi) = self.order[start..end].iter().fold(
                    (f64::INFINITY, f64::NEG_INFINITY),
                    |(lo, hi), &i| {
                        let v = self.points[i as usize * self.dim + a];
                        (lo.min(v), hi.max(v))
                    },
                );
                (a, hi - lo)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .map_or(0, |(a, _)| a);
        let mid = (start + end) / 2;
        let (dim, points) = (self.dim, &self.points);
        self.order[start..end].select_nth_unstable_by(mid - start, |&i, &j| {
            points[i as usize * dim + axis].total_cmp(&points[j as usize * dim + axis])
        });
        let value = self.points[self.order[mid] as usize * self.dim + axis];
        self.nodes.push(Node::Split {
            axis: axis as u32,
            value,
            left: 0,
            right: 0,
        });
        let left = self.build(start, mid);
        let right = self.build(mid, end);
        self.nodes[id as usize] = Node::Split {
            axis: axis as u32,
            value,
            left,
            right,
        };
        id
    }

    /// Index of the point nearest to `query` (ties go to the lower index), and its squared distance.
    pub fn nearest(&self, query: &[f64]) -> (usize, f64) {
        let mut best = [(usize::MAX, f64::INFINITY); 1];
        self.descend(query, &mut best);
        best[0]
    }

    /// The index of the point nearest to each of `queries` (flat, `dim` values each), as
    /// [`KdTree::nearest`] finds it. The queries are searched grouped by the leaf each one falls
    /// in, so that consecutive searches walk the same nodes and leaves while they are in the
    /// cache.
    pub fn nearest_each(&self, queries: &[f64]) -> Vec<u32> {
        let mut keyed: Vec<u64> = queries
            .chunks_exact(self.dim)
            .enumerate()
            .map(|(i, q)| (u64::from(self.home_leaf(q)) << 32) | i as u64)
            .collect();
        keyed.sort_unstable();
        let mut nearest = vec![0; keyed.len()];
        for key in keyed {
            let i = key as u32 as usize;
            nearest[i] = self.nearest(&queries[i * self.dim..(i + 1) * self.dim]).0 as u32;
        }
        nearest
    }

    /// The leaf a search for `query` visits first.
    fn home_leaf(&self, query: &[f64]) -> u32 {
        let mut node = 0;
        while let Some(&Node::Split {
            axis,
            value,
            left,
            right,
        }) = self.nodes.get(node as usize)
        {
            node = if query[axis as usize] - value < 0.0 {
                left
            } else {
                right
            };
        }
        node
    }

    /// The nearest point's index, its squared distance, and the second-nearest squared distance
    /// (infinite when the tree holds one point).
    pub fn nearest_two(&self, query: &[f64]) -> (usize, f64, f64) {
        let mut best = [(usize::MAX, f64::INFINITY); 2];
        self.descend(query, &mut best);
        (best[0].0, best[0].1, best[1].1)
    }

    /// Calls `visit` with the index and squared distance of every point within squared
    /// distance `radius2` of `query` (in no particular order).
    pub fn for_each_within(&self, query: &[f64], radius2: f64, visit: &mut impl FnMut(usize, f64)) {
        debug_assert_eq!(query.len(), self.dim);
        if self.nodes.is_empty() {
            return;
        }
        if self.dim == DESCRIPTOR_DIM {
            self.visit_within::<DESCRIPTOR_DIM>(0, query, radius2, visit);
        } else {
            self.visit_within::<0>(0, query, radius2, visit);
        }
    }

    /// `D` is the dimension, or 0 for "read it from the tree" (see [`LeafColumns::distances`]).
    fn visit_within<const D: usize>(
        &self,
        node: u32,
        query: &[f64],
        radius2: f64,
        visit: &mut impl FnMut(usize, f64),
    ) {
        match self.nodes[node as usize] {
            Node::Leaf {
                start,
                end,
                columns,
            } => {
                let leaf = self.leaf(start, end, columns);
                for (block, order) in self.order[start as usize..end as usize]
                    .chunks(LANES)
                    .enumerate()
                {
                    let distances = leaf.distances::<D>(block, query);
                    for (&i, &d) in order.iter().zip(&distances) {
                        if d <= radius2 {
                            visit(i as usize, d);
                        }
                    }
                }
            }
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let diff = query[axis as usize] - value;
                if diff < 0.0 || diff * diff <= radius2 {
                    self.visit_within::<D>(left, query, radius2, visit);
                }
                if diff >= 0.0 || diff * diff <= radius2 {
                    self.visit_within::<D>(right, query, radius2, visit);
                }
            }
        }
    }

    fn descend<const N: usize>(&self, query: &[f64], best: &mut [(usize, f64); N]) {
        debug_assert_eq!(query.len(), self.dim);
        if self.nodes.is_empty() {
            return;
        }
        // Per-axis offset of the query from the current cell, for the incremental lower bound
        // on the distance to a cell (Arya & Mount): far cells are pruned on their whole box.
        let (mut offset, mut query32) = ([0.0f64; MAX_DIM], [0.0f32; MAX_DIM]);
        let (mut offset_vec, mut query32_vec);
        let (offset, query32) = if self.dim <= MAX_DIM {
            (&mut offset[..self.dim], &mut query32[..self.dim])
        } else {
            offset_vec = vec![0.0; self.dim];
            query32_vec = vec![0.0; self.dim];
            (&mut offset_vec[..], &mut query32_vec[..])
        };
        match Probe::new(query, query32, &self.largest) {
            Some(probe) if self.dim == DESCRIPTOR_DIM => {
                self.search::<N, DESCRIPTOR_DIM>(0, &probe, best, 0.0, offset)
            }
            Some(probe) => self.search::<N, 0>(0, &probe, best, 0.0, offset),
            None => self.scan(query, best),
        }
    }

    /// What [`KdTree::search`] finds, by looking at every point: for queries whose distances
    /// `f32` cannot hold.
    fn scan<const N: usize>(&self, query: &[f64], best: &mut [(usize, f64); N]) {
        for i in 0..self.len() {
            keep_nearest(best, i, squared_distance(self.point(i), query));
        }
    }

    /// Keeps the N nearest points seen so far, sorted, in `best`. `D` is the dimension, or 0
    /// for "read it from the tree".
    fn search<const N: usize, const D: usize>(
        &self,
        node: u32,
        probe: &Probe<'_>,
        best: &mut [(usize, f64); N],
        bound: f64,
        offset: &mut [f64],
    ) {
        match self.nodes[node as usize] {
            Node::Leaf {
                start,
                end,
                columns,
            } => {
                let order = self.order[start as usize..end as usize].chunks(LANES);
                let exact = self.leaf(start, end, columns);
                if best[N - 1].1 == f64::INFINITY {
                    // The first leaf, before there is a distance to beat: every point exactly.
                    for (block, order) in order.enumerate() {
                        let distances = exact.distances::<D>(block, probe.query);
                        for (&i, &d) in order.iter().zip(&distances) {
                            keep_nearest(best, i as usize, d);
                        }
                    }
                    return;
                }
                let rounded = self.leaf32(start, end, columns);
                for (block, order) in order.enumerate() {
                    let distances = rounded.distances::<D>(block, probe.query32);
                    // Most blocks hold no point as near as the N-th best: one test for all,
                    // in f32 against the limit rounded up (a point it lets through that the
                    // f64 limit would not is only computed exactly for nothing).
                    let limit = round_up_to_f32(best[N - 1].1 + probe.margin);
                    if distances.iter().all(|&d| d > limit) {
                        continue;
                    }
                    for (j, (&i, &d)) in order.iter().zip(&distances).enumerate() {
                        if d <= limit {
                            let d = exact.distance::<D>(block * LANES + j, probe.query);
                            keep_nearest(best, i as usize, d);
                        }
                    }
                }
            }
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let axis = axis as usize;
                let diff = probe.query[axis] - value;
                let (near, far) = if diff < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                self.search::<N, D>(near, probe, best, bound, offset);
                let old = offset[axis];
                let far_bound = bound - old * old + diff * diff;
                if far_bound <= best[N - 1].1 {
                    offset[axis] = diff;
                    self.search::<N, D>(far, probe, best, far_bound, offset);
                    offset[axis] = old;
                }
            }
        }
    }
}

/// Puts point `i` at squared distance `d` into `best` (the N nearest so far, sorted by distance
/// and then index) if it belongs there.
#[inline]
fn keep_nearest<const N: usize>(best: &mut [(usize, f64); N], i: usize, d: f64) {
    let last = &best[N - 1];
    if d < last.1 || (d == last.1 && i < last.0) {
        let mut at = N - 1;
        while at > 0 && (d < best[at - 1].1 || (d == best[at - 1].1 && i < best[at - 1].0)) {
            best[at] = best[at - 1];
            at -= 1;
        }
        best[at] = (i, d);
    }
}

/// A query as a search uses it: its coordinates, their `f32` roundings, and a margin that
/// bounds how far a point's distance in `f32` can be from its exact one.
struct Probe<'a> {
    query: &'a [f64],
    query32: &'a [f32],
    margin: f64,
}

impl<'a> Probe<'a> {
    /// Rounds `query` into `query32`; `None` when `f32` could overflow on it.
    ///
    /// The margin: with u = 2^-24, rounding a coordinate difference v - q through `f32` is off
    /// by at most about 2u (|v| + |q|), its square by 4u (|v| + |q|)^2, and the sum of `dim`
    /// squares adds at most dim * u of relative error. 32u times the sum over the axes of
    /// (largest |v| + |q|)^2 is more than all of that together, and far less than the gaps
    /// between neighbours' distances: a point whose rounded distance exceeds the best exact
    /// one by more than the margin cannot be nearer, and every other point's distance is then
    /// computed exactly, so the answer is the exact one.
    fn new(query: &'a [f64], query32: &'a mut [f32], largest: &[f64]) -> Option<Probe<'a>> {
        let mut spread = 0.0;
        for ((q32, &q), &v) in query32.iter_mut().zip(query).zip(largest) {
            *q32 = q as f32;
            spread += (v + q.abs()) * (v + q.abs());
        }
        // Every rounded square and sum stays far below f32's largest value, 3.4e38.
        (spread < 1e30).then_some(Probe {
            query,
            query32,
            // (The second term covers results too small for f32's normal numbers.)
            margin: 32.0 * f64::from(f32::EPSILON / 2.0) * spread + f64::from(f32::MIN_POSITIVE),
        })
    }
}

impl KdTree {
    /// The exact columns of the leaf covering `start..end` whose columns begin at `columns`.
    #[inline]
    fn leaf(&self, start: u32, end: u32, columns: u32) -> LeafColumns<'_, f64> {
        LeafColumns::of(&self.leaf_columns, start, end, columns, self.dim)
    }

    /// The rounded columns of the same leaf.
    #[inline]
    fn leaf32(&self, start: u32, end: u32, columns: u32) -> LeafColumns<'_, f32> {
        LeafColumns::of(&self.leaf_columns32, start, end, columns, self.dim)
    }
}

/// One leaf's coordinates, in blocks of [`LANES`] points stored axis by axis.
struct LeafColumns<'a, T> {
    dim: usize,
    columns: &'a [T],
}

impl<'a, T> LeafColumns<'a, T>
where
    T: Copy + Default + std::ops::Sub<Output = T> + std::ops::Mul<Output = T> + std::ops::AddAssign,
{
    #[inline]
    fn of(all: &'a [T], start: u32, end: u32, columns: u32, dim: usize) -> LeafColumns<'a, T> {
        let len = ((end - start) as usize).next_multiple_of(LANES) * dim;
        let columns = columns as usize;
        LeafColumns {
            dim,
            columns: &all[columns..columns + len],
        }
    }

    /// Block `block`'s coordinates, one array of [`LANES`] values per axis. `D` is the
    /// dimension when it is known at compile time, so that loops over the axes unroll and
    /// their sums stay in registers, or 0 to read it from the leaf.
    #[inline(always)]
    fn block<const D: usize>(&self, block: usize) -> impl Iterator<Item = &'a [T; LANES]> {
        let dim = if D == 0 { self.dim } else { D };
        self.columns[block * dim * LANES..(block + 1) * dim * LANES]
            .chunks_exact(LANES)
            .map(|axis| axis.try_into().expect("chunks of LANES values"))
    }

    /// Squared distances from `query` to the leaf's points `block * LANES..`, each summed
    /// over the axes in order (in `f64`, the values [`squared_distance`] gives, bit for bit;
    /// infinite past the leaf's last point).
    #[inline(always)]
    fn distances<const D: usize>(&self, block: usize, query: &[T]) -> [T; LANES] {
        let mut sums = [T::default(); LANES];
        for (lanes, &q) in self.block::<D>(block).zip(query) {
            for (sum, &v) in sums.iter_mut().zip(lanes) {
                let t = v - q;
                *sum += t * t;
            }
        }
        sums
    }

    /// The squared distance from `query` to the leaf's point `j`, summed as
    /// [`LeafColumns::distances`] sums it.
    #[inline]
    fn distance<const D: usize>(&self, j: usize, query: &[T]) -> T {
        let mut sum = T::default();
        for (lanes, &q) in self.block::<D>(j / LANES).zip(query) {
            let t = lanes[j % LANES] - q;
            sum += t * t;
        }
        sum
    }
}

/// Points whose distances are computed together, in registers.
const LANES: usize = 8;

/// The dimension the searches are compiled for separately, with their loops over the axes
/// unrolled: the duty-factor descriptor's (one value per leg).
const DESCRIPTOR_DIM: usize = 6;

/// The smallest `f32` at or above `x`: `d > round_up_to_f32(x)` implies `f64::from(d) > x`.
fn round_up_to_f32(x: f64) -> f32 {
    let rounded = x as f32;
    if f64::from(rounded) < x {
        rounded.next_up()
    } else {
        rounded
    }
}

/// Dimensions handled without allocating per query.
const MAX_DIM: usize = 16;

/// Squared Euclidean distance.
pub fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn nearest_agrees_with_a_linear_scan() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let dim = 6;
        let points: Vec<f64> = (0..2000 * dim).map(|_| rng.random()).collect();
        let tree = KdTree::new(points.clone(), dim);
        for _ in 0..500 {
            let q: Vec<f64> = (0..dim).map(|_| rng.random_range(-0.2..1.2)).collect();
            let brute = (0..2000)
                .map(|i| (i, squared_distance(&points[i * dim..(i + 1) * dim], &q)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .unwrap();
            assert_eq!(tree.nearest(&q), brute);
        }
    }

    #[test]
    fn nearest_each_answers_as_nearest_does() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let dim = 6;
        let tree = KdTree::new((0..3000 * dim).map(|_| rng.random()).collect(), dim);
        let queries: Vec<f64> = (0..700 * dim)
            .map(|_| rng.random_range(-0.1..1.1))
            .collect();
        let each = tree.nearest_each(&queries);
        let one_by_one: Vec<u32> = queries
            .chunks(dim)
            .map(|q| tree.nearest(q).0 as u32)
            .collect();
        assert_eq!(each, one_by_one);
        assert!(tree.nearest_each(&[]).is_empty());
    }

    /// The rounded distances rank points only within their margin: ties, near-ties, points
    /// far smaller or larger than f32 keeps apart, and queries f32 cannot hold all get the
    /// exact answer.
    #[test]
    fn searches_are_exact_at_every_scale_and_on_ties() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        // 4-D goes through the searches for any dimension, 6-D through those compiled for it.
        for (dim, side) in [(4, 5usize), (6, 4)] {
            let brute = |points: &[f64], q: &[f64]| {
                (0..points.len() / dim)
                    .map(|i| (i, squared_distance(&points[i * dim..(i + 1) * dim], q)))
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                    .unwrap()
            };
            // A lattice: many queries are exactly as far from two or more points.
            let lattice: Vec<f64> = (0..side.pow(dim as u32) * dim)
                .map(|k| ((k / dim) / side.pow((k % dim) as u32) % side) as f64 * 0.25)
                .collect();
            for scale in [1.0, 1e-30, 1e-3, 1e12, 1e20] {
                let points: Vec<f64> = lattice.iter().map(|v| v * scale).collect();
                let tree = KdTree::new(points.clone(), dim);
                for _ in 0..400 {
                    // Half the queries on the lattice's half-steps (ties), half a hair off them.
                    let q: Vec<f64> = (0..dim)
                        .map(|_| {
                            let v = rng.random_range(0..2 * side - 1) as f64 * 0.125;
                            let nudge = if rng.random() {
                                0.0
                            } else {
                                1e-9 * rng.random::<f64>()
                            };
                            (v + nudge) * scale
                        })
                        .collect();
                    assert_eq!(tree.nearest(&q), brute(&points, &q), "scale {scale}, {q:?}");
                }
            }
        }
    }

    #[test]
    fn the_points_within_a_radius_are_those_a_linear_scan_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let dim = 6;
        let points: Vec<f64> = (0..1500 * dim).map(|_| rng.random()).collect();
        let tree = KdTree::new(points.clone(), dim);
        for radius in [0.0, 0.2, 0.45, 3.0] {
            let q: Vec<f64> = (0..dim).map(|_| rng.random()).collect();
            let mut found = Vec::new();
            tree.for_each_within(&q, radius * radius, &mut |i, d| found.push((i, d)));
            found.sort_by_key(|&(i, _)| i);
            let scan: Vec<(usize, f64)> = (0..1500)
                .map(|i| (i, squared_distance(&points[i * dim..(i + 1) * dim], &q)))
                .filter(|&(_, d)| d <= radius * radius)
                .collect();
            assert_eq!(found, scan, "radius {radius}");
        }
    }

    #[test]
    fn nearest_two_finds_the_runner_up() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let points: Vec<f64> = (0..300 * 3).map(|_| rng.random()).collect();
        let tree = KdTree::new(points.clone(), 3);
        for _ in 0..200 {
            let q: Vec<f64> = (0..3).map(|_| rng.random()).collect();
            let mut d: Vec<f64> = points.chunks(3).map(|p| squared_distance(p, &q)).collect();
            d.sort_by(f64::total_cmp);
            let (i, d1, d2) = tree.nearest_two(&q);
            assert_eq!((i, d1), tree.nearest(&q));
            assert_eq!((d1, d2), (d[0], d[1]));
        }
    }

    #[test]
    fn limits_round_up_to_the_nearest_f32_above() {
        for x in [0.1, 1.0, 1e-40, 3.0e38, 123_456_789.123, f64::from(0.3f32)] {
            let up = round_up_to_f32(x);
            assert!(
                f64::from(up) >= x && f64::from(up.next_down()) < x,
                "{x}: {up}"
            );
        }
        assert_eq!(round_up_to_f32(1e39), f32::INFINITY);
    }

    #[test]
    fn tiny_and_duplicate_sets() {
        let tree = KdTree::new(vec![0.5, 0.5, 0.5, 0.5, 0.1, 0.9], 2);
        assert_eq!(tree.nearest(&[0.5, 0.5]).0, 0, "ties go to the lower index");
        assert_eq!(tree.nearest(&[0.0, 1.0]).0, 2);
        assert!(KdTree::new(vec![], 3).is_empty());
    }
}
