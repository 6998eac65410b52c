//! Centroidal Voronoi tessellation by k-means: k-means++ seeding and Lloyd iterations over
//! uniform samples of [0, 1]^dim, seeded, on all cores, with results independent of the number
//! of threads (partial sums are merged in a fixed chunk order).
//!
//! Seeding uses the triangle inequality to touch only the clusters a new centre can steal from
//! (each cluster holding its members' coordinates, scanned on all cores at large k), and a
//! Fenwick tree to draw the next centre in O(log N); Lloyd iterations keep Hamerly-style
//! distance bounds so that points far from any boundary are not searched again.

use super::kdtree::{squared_distance, KdTree};
use crate::util::parallel::map_on_cores;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What to compute: k centroids in [0, 1]^dim from `samples` uniform points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CvtParams {
    /// Centroids (niches).
    pub k: usize,
    /// Dimension of the space.
    pub dim: usize,
    /// Uniform samples the centroids are fitted to.
    pub samples: usize,
    /// Seed of the samples and the seeding.
    pub seed: u64,
}

/// Where the computation is, for progress bars.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CvtProgress {
    /// `done` of `k` centres seeded.
    Seeding {
        /// Centres chosen so far.
        done: usize,
        /// Centres to choose.
        k: usize,
    },
    /// Lloyd iteration `iteration` finished with this summed squared centre shift.
    Iteration {
        /// The iteration, from 1.
        iteration: usize,
        /// Summed squared shift of the centres in it.
        shift: f64,
        /// The shift below which the iterations stop.
        tolerance: f64,
    },
}

/// Lloyd iterations stop after this many (scikit-learn's default).
pub const MAX_ITERATIONS: usize = 300;
/// Relative tolerance on the summed squared centre shift (scikit-learn's default).
pub const RELATIVE_TOLERANCE: f64 = 1e-4;
const CHUNK: usize = 1 << 14;

/// Computes the centroids (a flat array of k * dim values).
pub fn compute(
    params: CvtParams,
    threads: usize,
    progress: &mut dyn FnMut(CvtProgress),
) -> Vec<f64> {
    let CvtParams {
        k,
        dim,
        samples,
        seed,
    } = params;
    assert!(
        k >= 1 && dim >= 1 && samples >= k,
        "need 1 <= k <= samples and dim >= 1"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<f64> = (0..samples * dim).map(|_| rng.random::<f64>()).collect();
    let tolerance = RELATIVE_TOLERANCE * mean_variance(&points, dim);
    let source = Samples { seed, samples, dim };
    // The seeding consumes the samples; the Lloyd iterations read them chunk by chunk,
    // regenerated: 48 MB fewer held at 1,000,000 samples, for a few milliseconds per iteration.
    let threads = threads.max(1);
    let mut centres = seed_plus_plus(points, &source, k, threads, &mut rng, progress);
    lloyd(&source, &mut centres, tolerance, threads, progress);
    centres
}

/// The uniform samples of a CVT: the first `samples * dim` draws of the seeded generator, so any
/// chunk of them can be generated again from the position where it starts in the stream.
struct Samples {
    seed: u64,
    samples: usize,
    dim: usize,
}

impl Samples {
    /// Appends sample `i` (`dim` values) to `out`.
    fn push_point(&self, i: usize, out: &mut Vec<f64>) {
        let mut rng = self.stream_at(i);
        out.extend((0..self.dim).map(|_| rng.random::<f64>()));
    }

    /// The generator positioned at the first coordinate of sample `i`.
    fn stream_at(&self, i: usize) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        // Each f64 takes one 64-bit draw, two 32-bit words of the stream.
        rng.set_word_pos(2 * (i * self.dim) as u128);
        rng
    }

    /// Chunk `c` (samples `c * CHUNK` on, at most CHUNK of them) into `out`.
    fn chunk(&self, c: usize, out: &mut Vec<f64>) {
        let start = c * CHUNK;
        let end = ((c + 1) * CHUNK).min(self.samples);
        let mut rng = self.stream_at(start);
        out.clear();
        out.extend((0..(end - start) * self.dim).map(|_| rng.random::<f64>()));
    }
}

/// Mean squared distance from `samples` fresh uniform points (seeded) to their nearest centroid.
pub fn inertia(centroids: &KdTree, dim: usize, samples: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut total = 0.0;
    let mut q = vec![0.0; dim];
    for _ in 0..samples {
        q.iter_mut().for_each(|v| *v = rng.random());
        total += centroids.nearest(&q).1;
    }
    total / samples as f64
}

/// Sample entries side by side: index, squared distance to its cluster's centre, coordinates.
struct Entries {
    index: Vec<u32>,
    nearest: Vec<f64>,
    coords: Vec<f64>,
}

impl Entries {
    fn len(&self) -> usize {
        self.index.len()
    }

    fn truncate(&mut self, len: usize, dim: usize) {
        self.index.truncate(len);
        self.nearest.truncate(len);
        self.coords.truncate(len * dim);
    }

    fn move_within(&mut self, from: usize, len: usize, to: usize, dim: usize) {
        let entries = (
            &mut self.index[..],
            &mut self.nearest[..],
            &mut self.coords[..],
        );
        move_entries(entries, from, len, to, dim);
    }
}

/// Copies the `len` entries from `from` on to `to` on (the ranges may overlap) in side-by-side
/// arrays of entries: indices, distances, coordinates.
fn move_entries(
    (index, nearest, coords): (&mut [u32], &mut [f64], &mut [f64]),
    from: usize,
    len: usize,
    to: usize,
    dim: usize,
) {
    index.copy_within(from..from + len, to);
    nearest.copy_within(from..from + len, to);
    coords.copy_within(from * dim..(from + len) * dim, to * dim);
}

/// A cluster's members: `len` entries of the arena from `start`.
#[derive(Clone, Copy)]
struct Span {
    start: usize,
    len: usize,
}

/// One thread's share of the clusters: their spans and radii, and the stretch of the arena
/// that holds them, which starts `offset` entries into it.
struct Share<'a> {
    spans: &'a mut [Span],
    radius: &'a mut [f64],
    offset: usize,
    index: &'a mut [u32],
    nearest: &'a mut [f64],
    coords: &'a mut [f64],
}

/// Extra room of the arena beyond the samples, as a fraction of them: each compaction moves
/// them all (a few tens of milliseconds at 1,000,000), and the room costs memory.
const ARENA_SLACK: usize = 16;

/// The seeding's clusters. Every sample is in one; the members are stored cluster after
/// cluster in one arena, so that the scan of a cluster reads memory in order instead of jumping
/// through arrays of all the samples. A cluster only loses members once made; a new one goes
/// at the arena's end, and when the end reaches the capacity (fixed up front) the arena is
/// compacted in place: no reallocation, and none of the scattered small allocations that a
/// list per cluster leaves behind.
struct Clusters {
    dim: usize,
    arena: Entries,
    spans: Vec<Span>,
    /// Each cluster's largest squared distance of a member to its centre.
    radius: Vec<f64>,
}

impl Clusters {
    /// One cluster of all the samples, at squared distances `nearest` from its centre.
    fn new(mut coords: Vec<f64>, mut nearest: Vec<f64>, dim: usize) -> Clusters {
        let n = nearest.len();
        let slack = n / ARENA_SLACK + 64;
        let mut index = Vec::with_capacity(n + slack);
        index.extend(0..n as u32);
        nearest.reserve_exact(slack);
        coords.reserve_exact(slack * dim);
        Clusters {
            dim,
            radius: vec![nearest.iter().copied().fold(0.0, f64::max)],
            arena: Entries {
                index,
                nearest,
                coords,
            },
            spans: vec![Span { start: 0, len: n }],
        }
    }

    /// The clusters in consecutive shares of `per` clusters (the last may hold fewer).
    fn shares(&mut self, per: usize) -> Vec<Share<'_>> {
        let dim = self.dim;
        let mut spans = &mut self.spans[..];
        let mut radius = &mut self.radius[..];
        let mut index = &mut self.arena.index[..];
        let mut nearest = &mut self.arena.nearest[..];
        let mut coords = &mut self.arena.coords[..];
        let mut offset = 0;
        let mut shares = Vec::new();
        while !spans.is_empty() {
            let take = per.min(spans.len());
            let (mine, rest) = std::mem::take(&mut spans).split_at_mut(take);
            spans = rest;
            let (my_radius, rest) = std::mem::take(&mut radius).split_at_mut(take);
            radius = rest;
            let end = spans
                .first()
                .map_or(offset + index.len(), |next| next.start);
            let (my_index, rest) = std::mem::take(&mut index).split_at_mut(end - offset);
            index = rest;
            let (my_nearest, rest) = std::mem::take(&mut nearest).split_at_mut(end - offset);
            nearest = rest;
            let (my_coords, rest) = std::mem::take(&mut coords).split_at_mut((end - offset) * dim);
            coords = rest;
            shares.push(Share {
                spans: mine,
                radius: my_radius,
                offset,
                index: my_index,
                nearest: my_nearest,
                coords: my_coords,
            });
            offset = end;
        }
        shares
    }

    /// Adds the cluster of the members `parts` stole, in their order. Their coordinates are
    /// generated again from the samples' stream rather than carried: the first centres steal
    /// hundreds of thousands of samples each, and carrying their coordinates cost 30 MB.
    fn add(&mut self, parts: &[Stolen], source: &Samples) {
        let len: usize = parts.iter().map(|p| p.index.len()).sum();
        if self.arena.len() + len > self.arena.index.capacity() {
            self.compact();
        }
        let start = self.arena.len();
        for part in parts {
            self.arena.index.extend_from_slice(&part.index);
            self.arena.nearest.extend_from_slice(&part.nearest);
            for &i in &part.index {
                source.push_point(i as usize, &mut self.arena.coords);
            }
        }
        self.spans.push(Span { start, len });
        let radius = parts
            .iter()
            .flat_map(|p| &p.nearest)
            .copied()
            .fold(0.0, f64::max);
        self.radius.push(radius);
    }

    /// Closes the gaps the clusters' lost members left, keeping every order.
    fn compact(&mut self) {
        let mut write = 0;
        for span in &mut self.spans {
            if span.start != write {
                self.arena
                    .move_within(span.start, span.len, write, self.dim);
            }
            span.start = write;
            write += span.len;
        }
        self.arena.truncate(write, self.dim);
    }
}

/// Below this many centres the seeding scans its clusters on one thread: spawning per centre
/// costs tens of microseconds, which only large CVTs repay (measured: docs/performance.md).
const PARALLEL_FROM: usize = 8192;

/// What a scan of some clusters takes from them for a new centre: the members now nearer to
/// it (in cluster order), their squared distances to it, and by how much each one dropped.
#[derive(Default)]
struct Stolen {
    index: Vec<u32>,
    nearest: Vec<f64>,
    deltas: Vec<f64>,
}

/// Moves the members of `share`'s clusters (whose centres are `centres`) that are nearer to
/// `centre` into `stolen`, updating the radii.
fn steal(share: Share<'_>, centres: &[f64], centre: &[f64], stolen: &mut Stolen) {
    let dim = centre.len();
    stolen.index.clear();
    stolen.nearest.clear();
    stolen.deltas.clear();
    let Share {
        spans,
        radius,
        offset,
        index,
        nearest,
        coords,
    } = share;
    for ((span, radius), own) in spans.iter_mut().zip(radius).zip(centres.chunks_exact(dim)) {
        // A point x of the cluster can only move if d(x, new) < d(x, own) <= radius, which
        // needs d(own, new) < 2 radius.
        let gap = squared_distance(own, centre);
        if gap >= 4.0 * *radius {
            continue;
        }
        let start = span.start - offset;
        let mut new_radius = 0.0f64;
        let mut kept = start;
        for at in start..start + span.len {
            let old = nearest[at];
            // The same bound point by point: x stays unless d(own, new) < 2 d(x, own). Most
            // members are decided here without reading their coordinates. The margin keeps
            // rounding from ever skipping a point the distance would have moved.
            if gap <= 4.0 * old * (1.0 + 1e-9) {
                let d = squared_distance(&coords[at * dim..(at + 1) * dim], centre);
                if d < old {
                    stolen.index.push(index[at]);
                    stolen.nearest.push(d);
                    stolen.deltas.push(d - old);
                    continue;
                }
            }
            new_radius = new_radius.max(old);
            if kept != at {
                move_entries((&mut *index, &mut *nearest, &mut *coords), at, 1, kept, dim);
            }
            kept += 1;
        }
        span.len = kept - start;
        *radius = new_radius;
    }
}

/// k-means++: each new centre is a sample drawn with probability proportional to its squared
/// distance to the nearest centre so far. Takes the samples (they become the clusters' arena).
fn seed_plus_plus(
    points: Vec<f64>,
    source: &Samples,
    k: usize,
    threads: usize,
    rng: &mut ChaCha8Rng,
    progress: &mut dyn FnMut(CvtProgress),
) -> Vec<f64> {
    let dim = source.dim;
    let n = points.len() / dim;
    let first = rng.random_range(0..n);
    let mut centres: Vec<f64> = points[first * dim..(first + 1) * dim].to_vec();
    let nearest: Vec<f64> = points
        .chunks_exact(dim)
        .map(|p| squared_distance(p, &centres))
        .collect();
    let mut weights = Fenwick::new(&nearest);
    let mut clusters = Clusters::new(points, nearest, dim);
    let mut centre = Vec::with_capacity(dim);
    // One buffer per thread for what its scan steals, kept across centres.
    let mut parts: Vec<Stolen> = (0..threads).map(|_| Stolen::default()).collect();
    for c in 1..k {
        let total = weights.total();
        let chosen = if total > 0.0 {
            weights.find(rng.random::<f64>() * total)
        } else {
            rng.random_range(0..n)
        };
        centre.clear();
        source.push_point(chosen, &mut centre);
        // The clusters are scanned in consecutive shares, one per thread, and the draws'
        // weights updated afterwards in cluster order: the same sums whatever the threads.
        let per = if c >= PARALLEL_FROM {
            c.div_ceil(threads)
        } else {
            c
        };
        std::thread::scope(|scope| {
            let mut shares = clusters
                .shares(per)
                .into_iter()
                .zip(centres.chunks(per * dim))
                .zip(&mut parts);
            let ((share, own), out) = shares.next().expect("at least one cluster");
            let centre = &centre;
            for ((share, centres), out) in shares {
                scope.spawn(move || steal(share, centres, centre, out));
            }
            steal(share, own, centre, out);
        });
        let used = &parts[..c.div_ceil(per)];
        for part in used {
            for (&i, &delta) in part.index.iter().zip(&part.deltas) {
                weights.add(i as usize, delta);
            }
        }
        clusters.add(used, source);
        centres.extend_from_slice(&centre);
        if c % 256 == 0 || c + 1 == k {
            progress(CvtProgress::Seeding { done: c + 1, k });
        }
    }
    centres
}

/// Per point: assigned centre, upper bound on its distance, lower bound on the second nearest.
struct Bounds {
    assigned: Vec<u32>,
    upper: Vec<f64>,
    lower: Vec<f64>,
}

fn lloyd(
    samples: &Samples,
    centres: &mut [f64],
    tolerance: f64,
    threads: usize,
    progress: &mut dyn FnMut(CvtProgress),
) {
    let (n, dim) = (samples.samples, samples.dim);
    let k = centres.len() / dim;
    let mut bounds = Bounds {
        assigned: vec![0; n],
        upper: vec![f64::INFINITY; n],
        lower: vec![0.0; n],
    };
    let mut drift = vec![0.0; k];
    // The centres the bounds were last made exact against.
    let mut previous = centres.to_vec();
    for iteration in 1..=MAX_ITERATIONS {
        let tree = KdTree::new(centres.to_vec(), dim);
        // In the first iteration every point is searched (its bounds are still unknown).
        let near =
            (iteration > 1).then(|| NearDrift::new(&previous, dim, &drift, &bounds, threads));
        let (sums, changed) = assign(samples, &tree, &drift, near.as_ref(), &mut bounds, threads);
        previous.copy_from_slice(centres);
        let mut shift = 0.0;
        for j in 0..k {
            let count = sums[j * (dim + 1) + dim];
            let old = &mut centres[j * dim..(j + 1) * dim];
            if count == 0.0 {
                drift[j] = 0.0; // an empty cluster keeps its centre
                continue;
            }
            let mut d2 = 0.0;
            for (a, v) in old.iter_mut().enumerate() {
                let new = sums[j * (dim + 1) + a] / count;
                d2 += (new - *v) * (new - *v);
                *v = new;
            }
            drift[j] = d2.sqrt();
            shift += d2;
        }
        progress(CvtProgress::Iteration {
            iteration,
            shift,
            tolerance,
        });
        if (changed == 0 && iteration > 1) || shift <= tolerance {
            break;
        }
    }
}

/// Centres per task when [`NearDrift::new`] spreads its queries over the cores.
const CENTRES_PER_TASK: usize = 512;

/// How far, per centre, the second-nearest centre of its points can have come closer.
/// Hamerly's bound lowers every point's second-nearest distance by the largest drift of all k
/// centres, and at large k a few centres near the cube's faces keep that large while most
/// settle; only the centres near a point can become its nearest.
struct NearDrift {
    /// Per centre a: the largest drift among the other centres within `reach[a]` of a.
    drift: Vec<f64>,
    /// Per centre a: the radius around a that `drift` covers.
    reach: Vec<f64>,
    /// The largest drift of all.
    largest: f64,
}

impl NearDrift {
    /// For a point x of centre a with u >= d(x, a) and l <= d(x, j) for every other centre j,
    /// all at their `previous` positions: a centre j farther than R = reach[a] from a is
    /// farther than R - u from x, so after moving it is farther than R - u - largest; a centre
    /// within R is at least l - drift[a] away. R is twice the largest u of a's points plus
    /// twice the largest drift, so that the first term never decides a point that stays.
    fn new(
        previous: &[f64],
        dim: usize,
        drift: &[f64],
        bounds: &Bounds,
        threads: usize,
    ) -> NearDrift {
        let k = drift.len();
        let largest = drift.iter().copied().fold(0.0, f64::max);
        let mut reach = vec![0.0f64; k];
        for (&a, &u) in bounds.assigned.iter().zip(&bounds.upper) {
            let r = &mut reach[a as usize];
            *r = r.max(u);
        }
        reach.iter_mut().for_each(|r| *r = 2.0 * (*r + largest));
        // Every centre's neighbours moved at most `typical`, except the few that moved more:
        // each centre looks for those within its reach in a tree of the movers alone. (Asking
        // from the movers' side needs the largest reach of all as every query's radius: at
        // k = 40,000 that was a tenth of the CVT's time.)
        let mut drifts = drift.to_vec();
        let typical = *drifts.select_nth_unstable_by(k * 9 / 10, f64::total_cmp).1;
        let movers: Vec<usize> = (0..k).filter(|&j| drift[j] > typical).collect();
        let at = |j: usize| &previous[j * dim..(j + 1) * dim];
        let movers_tree = KdTree::new(movers.iter().flat_map(|&j| at(j)).copied().collect(), dim);
        let ranges: Vec<std::ops::Range<usize>> = (0..k)
            .step_by(CENTRES_PER_TASK)
            .map(|start| start..(start + CENTRES_PER_TASK).min(k))
            .collect();
        let drift_near = map_on_cores(&ranges, threads, |range| {
            range
                .clone()
                .map(|a| {
                    // The margin keeps rounding from ever leaving out a mover the bound needs.
                    let r = reach[a] * (1.0 + 1e-9);
                    let mut near = typical;
                    movers_tree.for_each_within(at(a), r * r, &mut |m, _| {
                        if movers[m] != a {
                            near = near.max(drift[movers[m]]);
                        }
                    });
                    near
                })
                .collect::<Vec<f64>>()
        })
        .concat();
        NearDrift {
            drift: drift_near,
            reach,
            largest,
        }
    }

    /// The lower bound of a point of centre `a` with bounds `upper` and `lower` after the move.
    fn lower(&self, a: usize, upper: f64, lower: f64) -> f64 {
        (lower - self.drift[a]).min(self.reach[a] - upper - self.largest)
    }
}

/// Assigns every point to its nearest centre (searching only where the bounds cannot decide),
/// returning per-centre coordinate sums and counts, and how many assignments changed.
/// One chunk's slices of [`Bounds`] (assigned centroid, upper and lower bound), which one
/// thread at a time updates.
type BoundsChunk<'a> = (&'a mut [u32], &'a mut [f64], &'a mut [f64]);

fn assign(
    samples: &Samples,
    tree: &KdTree,
    drift: &[f64],
    near: Option<&NearDrift>,
    bounds: &mut Bounds,
    threads: usize,
) -> (Vec<f64>, usize) {
    let k = tree.len();
    let dim = samples.dim;
    let chunks = samples.samples.div_ceil(CHUNK);
    let next = std::sync::atomic::AtomicUsize::new(0);
    // Chunks' sums are added up in chunk order (so the result does not depend on the number of
    // threads), each as soon as the ones before it are in: at most `window` chunks' sums (k *
    // (dim + 1) values each, 2.2 MB at k = 40,000) are held at once instead of all of them.
    let window = 2 * threads.max(1);
    let merge = std::sync::Mutex::new(Merge {
        next: 0,
        waiting: std::collections::BTreeMap::new(),
        total: vec![0.0; k * (dim + 1)],
        changed: 0,
    });
    let room = std::sync::Condvar::new();
    let lock = || merge.lock().unwrap_or_else(|p| p.into_inner());
    let bound_chunks: Vec<std::sync::Mutex<BoundsChunk<'_>>> = bounds
        .assigned
        .chunks_mut(CHUNK)
        .zip(bounds.upper.chunks_mut(CHUNK))
        .zip(bounds.lower.chunks_mut(CHUNK))
        .map(|((a, u), l)| std::sync::Mutex::new((a, u, l)))
        .collect();
    std::thread::scope(|scope| {
        for _ in 0..threads.min(chunks) {
            scope.spawn(|| loop {
                let c = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if c >= chunks {
                    break;
                }
                // The chunk `next` is being computed by another thread, so this wait ends.
                let mut m = lock();
                while c >= m.next + window {
                    m = room.wait(m).unwrap_or_else(|p| p.into_inner());
                }
                drop(m);
                let mut guard = bound_chunks[c].lock().expect("chunk lock");
                let (assigned, upper, lower) = &mut *guard;
                let mut points = Vec::with_capacity(CHUNK * dim);
                samples.chunk(c, &mut points);
                let mut sums = vec![0.0; k * (dim + 1)];
                let mut changed = 0;
                for local in 0..assigned.len() {
                    let x = &points[local * dim..(local + 1) * dim];
                    let a = assigned[local] as usize;
                    if let Some(near) = near {
                        lower[local] = near.lower(a, upper[local], lower[local]);
                    }
                    upper[local] += drift[a];
                    if upper[local] > lower[local] {
                        upper[local] = squared_distance(x, tree.point(a)).sqrt();
                        if upper[local] > lower[local] {
                            let (best, d1, d2) = tree.nearest_two(x);
                            if best != a {
                                changed += 1;
                            }
                            assigned[local] = best as u32;
                            upper[local] = d1.sqrt();
                            lower[local] = d2.sqrt();
                        }
                    }
                    let a = assigned[local] as usize;
                    let s = &mut sums[a * (dim + 1)..(a + 1) * (dim + 1)];
                    for (acc, v) in s.iter_mut().zip(x) {
                        *acc += v;
                    }
                    s[dim] += 1.0;
                }
                let mut guard = lock();
                let m = &mut *guard;
                m.waiting.insert(c, (sums, changed));
                while let Some((sums, changed)) = m.waiting.remove(&m.next) {
                    m.total.iter_mut().zip(&sums).for_each(|(t, s)| *t += s);
                    m.changed += changed;
                    m.next += 1;
                }
                drop(guard);
                room.notify_all();
            });
        }
    });
    let m = merge.into_inner().unwrap_or_else(|p| p.into_inner());
    debug_assert_eq!(m.next, chunks, "every chunk was added");
    (m.total, m.changed)
}

/// Chunks' sums waiting to be added in order, and the total so far.
struct Merge {
    /// The next chunk to add.
    next: usize,
    waiting: std::collections::BTreeMap<usize, (Vec<f64>, usize)>,
    total: Vec<f64>,
    changed: usize,
}

/// Mean over dimensions of the samples' variance (scikit-learn scales its tolerance by it).
fn mean_variance(points: &[f64], dim: usize) -> f64 {
    let n = (points.len() / dim) as f64;
    (0..dim)
        .map(|a| {
            let mean = points.iter().skip(a).step_by(dim).sum::<f64>() / n;
            points
                .iter()
                .skip(a)
                .step_by(dim)
                .map(|v| (v - mean) * (v - mean))
                .sum::<f64>()
                / n
        })
        .sum::<f64>()
        / dim as f64
}

/// A Fenwick (binary indexed) tree of non-negative weights: prefix sums and weighted draws.
struct Fenwick {
    tree: Vec<f64>,
}

impl Fenwick {
    fn new(weights: &[f64]) -> Fenwick {
        let n = weights.len();
        let mut tree = vec![0.0; n + 1];
        tree[1..].copy_from_slice(weights);
        for i in 1..=n {
            let j = i + (i & i.wrapping_neg());
            if j <= n {
                let v = tree[i];
                tree[j] += v;
            }
        }
        Fenwick { tree }
    }

    fn add(&mut self, i: usize, delta: f64) {
        let mut j = i + 1;
        while j < self.tree.len() {
            self.tree[j] += delta;
            j += j & j.wrapping_neg();
        }
    }

    fn total(&self) -> f64 {
        let mut j = self.tree.len() - 1;
        let mut sum = 0.0;
        while j > 0 {
            sum += self.tree[j];
            j -= j & j.wrapping_neg();
        }
        sum
    }

    /// The index whose cumulative weight range contains `target`.
    fn find(&self, mut target: f64) -> usize {
        let n = self.tree.len() - 1;
        let mut pos = 0;
        let mut step = n.next_power_of_two();
        while step > 0 {
            let next = pos + step;
            if next <= n && self.tree[next] <= target {
                target -= self.tree[next];
                pos = next;
            }
            step >>= 1;
        }
        pos.min(n - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fenwick_draws_in_proportion_to_weight() {
        let weights = [0.0, 1.0, 0.0, 3.0, 0.5, 0.0, 2.0];
        let f = Fenwick::new(&weights);
        assert!((f.total() - 6.5).abs() < 1e-12);
        assert_eq!(f.find(0.0), 1);
        assert_eq!(f.find(0.99), 1);
        assert_eq!(f.find(1.0), 3);
        assert_eq!(f.find(4.2), 4);
        assert_eq!(f.find(6.4), 6);
        let mut f = f;
        f.add(3, -3.0);
        assert_eq!(f.find(1.2), 4);
    }

    #[test]
    fn same_seed_same_centroids_whatever_the_threads() {
        let params = CvtParams {
            k: 50,
            dim: 3,
            samples: 40_000,
            seed: 9,
        };
        let one = compute(params, 1, &mut |_| {});
        let two = compute(params, 2, &mut |_| {});
        assert_eq!(one, two);
        let other = compute(CvtParams { seed: 10, ..params }, 2, &mut |_| {});
        assert_ne!(one, other);
        assert!(one.iter().all(|v| (0.0..=1.0).contains(v)));
    }

    #[test]
    fn the_centroids_are_the_ones_earlier_versions_computed() {
        // Cached centroid files are named by their parameters only, so a change of algorithm
        // that moves any value would silently mix two CVTs. 100,000 samples are 7 chunks, more
        // than the sums held at once on 1 or 2 threads. The value was computed before the sums
        // were merged as they arrive.
        let params = CvtParams {
            k: 300,
            dim: 6,
            samples: 100_000,
            seed: 7,
        };
        for threads in [1, 3] {
            let c = compute(params, threads, &mut |_| {});
            let bytes: Vec<u8> = c.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect();
            assert_eq!(
                crate::util::hash::Fnv1a::of(&bytes),
                0x744d_c959_a71a_a6e4,
                "{threads} threads"
            );
        }
    }

    #[test]
    fn the_seeding_is_the_same_on_one_thread_and_on_several() {
        // Past PARALLEL_FROM the clusters are scanned in ranges on several threads; the
        // weights must still be updated in the one-thread order, or the draws would differ.
        let (k, dim, samples) = (PARALLEL_FROM + 300, 3, 3 * (PARALLEL_FROM + 300));
        let seed = |threads: usize| {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let points: Vec<f64> = (0..samples * dim).map(|_| rng.random()).collect();
            let source = Samples {
                seed: 5,
                samples,
                dim,
            };
            seed_plus_plus(points, &source, k, threads, &mut rng, &mut |_| {})
        };
        let one = seed(1);
        assert_eq!(one.len(), k * dim);
        assert_eq!(one, seed(2));
        assert_eq!(one, seed(3));
    }

    #[test]
    fn lloyd_lowers_the_inertia_of_the_seeding() {
        let params = CvtParams {
            k: 64,
            dim: 2,
            samples: 20_000,
            seed: 1,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let points: Vec<f64> = (0..params.samples * 2)
            .map(|_| rng.random::<f64>())
            .collect();
        let source = Samples {
            seed: params.seed,
            samples: params.samples,
            dim: 2,
        };
        let seeded = seed_plus_plus(points, &source, params.k, 2, &mut rng, &mut |_| {});
        let final_ = compute(params, 2, &mut |_| {});
        let before = inertia(&KdTree::new(seeded, 2), 2, 20_000, 77);
        let after = inertia(&KdTree::new(final_, 2), 2, 20_000, 77);
        assert!(after < 0.9 * before, "inertia {before} -> {after}");
        // Hexagonal cells of area 1/64 (the optimal 2-D CVT) have a mean squared distance of
        // 2 * 5 / (36 sqrt 3) / 64 = 0.0025; allow a little for the square's boundary.
        assert!(after < 0.0030, "inertia {after}");
    }

    #[test]
    fn the_bounded_iterations_match_searching_every_point_every_time() {
        // The same seeding, then Lloyd iterations that look up every sample's nearest centre
        // in every iteration: the bounds may only skip work, never change an assignment.
        let params = CvtParams {
            k: 200,
            dim: 6,
            samples: 6_000,
            seed: 9,
        };
        let bounded = compute(params, 2, &mut |_| {});

        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let points: Vec<f64> = (0..params.samples * 6).map(|_| rng.random()).collect();
        let source = Samples {
            seed: params.seed,
            samples: params.samples,
            dim: 6,
        };
        let mut centres =
            seed_plus_plus(points.clone(), &source, params.k, 2, &mut rng, &mut |_| {});
        let tolerance = RELATIVE_TOLERANCE * mean_variance(&points, 6);
        let mut assigned = vec![0usize; params.samples];
        let mut iterations = 0;
        for iteration in 1..=MAX_ITERATIONS {
            iterations = iteration;
            let tree = KdTree::new(centres.clone(), 6);
            let mut sums = vec![0.0; params.k * 7];
            let mut changed = 0;
            for (x, a) in points.chunks_exact(6).zip(&mut assigned) {
                let (best, _) = tree.nearest(x);
                changed += usize::from(best != *a);
                *a = best;
                sums[best * 7..best * 7 + 6]
                    .iter_mut()
                    .zip(x)
                    .for_each(|(s, v)| *s += v);
                sums[best * 7 + 6] += 1.0;
            }
            let mut shift = 0.0;
            for j in 0..params.k {
                let count = sums[j * 7 + 6];
                if count == 0.0 {
                    continue;
                }
                for a in 0..6 {
                    let new = sums[j * 7 + a] / count;
                    shift += (new - centres[j * 6 + a]) * (new - centres[j * 6 + a]);
                    centres[j * 6 + a] = new;
                }
            }
            if (changed == 0 && iteration > 1) || shift <= tolerance {
                break;
            }
        }
        assert!(
            iterations > 10,
            "only {iterations} iterations: too few to test the bounds"
        );
        assert_eq!(bounded, centres);
    }

    #[test]
    fn bounds_skip_nothing_they_should_not() {
        // After convergence, every sample is assigned to its true nearest centre.
        let params = CvtParams {
            k: 30,
            dim: 4,
            samples: 5_000,
            seed: 4,
        };
        let centres = compute(params, 2, &mut |_| {});
        let tree = KdTree::new(centres.clone(), 4);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let points: Vec<f64> = (0..params.samples * 4)
            .map(|_| rng.random::<f64>())
            .collect();
        // Each centre is the mean of the samples nearest to it (to within the stop tolerance).
        let mut sums = vec![0.0; 30 * 5];
        for x in points.chunks(4) {
            let (j, _) = tree.nearest(x);
            for a in 0..4 {
                sums[j * 5 + a] += x[a];
            }
            sums[j * 5 + 4] += 1.0;
        }
        for j in 0..30 {
            for a in 0..4 {
                let mean = sums[j * 5 + a] / sums[j * 5 + 4];
                assert!(
                    (mean - centres[j * 4 + a]).abs() < 5e-3,
                    "centre {j} axis {a}"
                );
            }
        }
    }
}
