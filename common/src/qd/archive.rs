//! The behaviour-performance map: one elite per CVT niche, replaced only by a strictly better
//! candidate. Saved in the reference 45-column text format (what the paper's tools read and
//! write) and in a compact, versioned, checksummed binary format.
//!
//! Text columns, one line per elite, space separated:
//! `performance, centroid (dim values), descriptor (dim values), genome (genome_len values)`.
//! The centroid is the niche's CVT centre; the descriptor is what the elite's evaluation measured.
//! For the hexapod: 1 + 6 + 6 + 32 = 45 columns.

use crate::qd::cvt::Centroids;
use crate::util::codec::{self, Encoder, FrameError};
use crate::util::files::write_atomic;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// One elite: where it lives and what it did.
#[derive(Clone, Debug, PartialEq)]
pub struct Elite {
    /// The niche (centroid index).
    pub niche: usize,
    /// Its performance (m per evaluation for the hexapod).
    pub performance: f64,
    /// The behaviour descriptor it showed.
    pub descriptor: Vec<f64>,
    /// The genome that showed it.
    pub genome: Vec<f64>,
}

/// What an insertion did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Insertion {
    /// Filled an empty niche.
    Added,
    /// Beat the niche's elite.
    Replaced,
    /// Not better than the niche's elite.
    Rejected,
}

/// Summary statistics of the elites' performances (the reference log's columns, plus QD-score).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchiveStats {
    /// Filled niches.
    pub size: usize,
    /// Best performance.
    pub max: f64,
    /// Mean performance.
    pub mean: f64,
    /// Median performance.
    pub median: f64,
    /// 5th percentile of the performances.
    pub p5: f64,
    /// 95th percentile of the performances.
    pub p95: f64,
    /// Sum of the elites' performances.
    pub qd_score: f64,
}

/// Why an archive file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    /// The file cannot be read.
    #[error("cannot read the archive {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line of a text archive is not an elite of this map.
    #[error("archive {path}, line {line}: {why}")]
    Text {
        /// The file.
        path: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A binary archive is damaged or of another version.
    #[error("archive {path} is not a valid gaitmap binary archive: {why}")]
    Binary {
        /// The file.
        path: String,
        /// What is wrong with it.
        why: String,
    },
}

/// The map: a CVT and at most one elite per niche.
#[derive(Clone, Debug)]
pub struct Archive {
    centroids: Arc<Centroids>,
    genome_len: usize,
    /// Niche indices in the order they were first filled (parents are drawn from this list).
    filled: Vec<u32>,
    occupied: Vec<bool>,
    performance: Vec<f64>,
    descriptors: Vec<f64>,
    genomes: Vec<f64>,
}

impl Archive {
    /// An empty archive over `centroids` for genomes of `genome_len` genes.
    pub fn new(centroids: Arc<Centroids>, genome_len: usize) -> Archive {
        let k = centroids.len();
        let dim = centroids.dim;
        Archive {
            centroids,
            genome_len,
            filled: Vec::new(),
            occupied: vec![false; k],
            performance: vec![0.0; k],
            descriptors: vec![0.0; k * dim],
            genomes: vec![0.0; k * genome_len],
        }
    }

    /// The CVT.
    pub fn centroids(&self) -> &Arc<Centroids> {
        &self.centroids
    }

    /// Genes per genome.
    pub fn genome_len(&self) -> usize {
        self.genome_len
    }

    /// Number of niches.
    pub fn niches(&self) -> usize {
        self.occupied.len()
    }

    /// Number of filled niches.
    pub fn len(&self) -> usize {
        self.filled.len()
    }

    /// Whether no niche is filled.
    pub fn is_empty(&self) -> bool {
        self.filled.is_empty()
    }

    /// Filled niches in the order they were first filled.
    pub fn filled(&self) -> &[u32] {
        &self.filled
    }

    /// Puts a candidate in `niche` (the niche of `descriptor`, found beforehand) if the niche is
    /// empty or the candidate strictly better.
    pub fn insert_in(
        &mut self,
        niche: usize,
        genome: &[f64],
        performance: f64,
        descriptor: &[f64],
    ) -> Insertion {
        debug_assert_eq!(genome.len(), self.genome_len);
        let outcome = if !self.occupied[niche] {
            self.occupied[niche] = true;
            self.filled.push(niche as u32);
            Insertion::Added
        } else if performance > self.performance[niche] {
            Insertion::Replaced
        } else {
            return Insertion::Rejected;
        };
        let (dim, g) = (self.centroids.dim, self.genome_len);
        self.performance[niche] = performance;
        self.descriptors[niche * dim..(niche + 1) * dim].copy_from_slice(descriptor);
        self.genomes[niche * g..(niche + 1) * g].copy_from_slice(genome);
        outcome
    }

    /// The elite of `niche`, if any.
    pub fn elite(&self, niche: usize) -> Option<Elite> {
        if !*self.occupied.get(niche)? {
            return None;
        }
        Some(Elite {
            niche,
            performance: self.performance[niche],
            descriptor: self.descriptor(niche).to_vec(),
            genome: self.genome(niche).to_vec(),
        })
    }

    /// The genome stored in `niche` (zeros when empty).
    pub fn genome(&self, niche: usize) -> &[f64] {
        &self.genomes[niche * self.genome_len..(niche + 1) * self.genome_len]
    }

    /// The descriptor stored in `niche` (zeros when empty).
    pub fn descriptor(&self, niche: usize) -> &[f64] {
        let dim = self.centroids.dim;
        &self.descriptors[niche * dim..(niche + 1) * dim]
    }

    /// Performance of `niche`'s elite, if any.
    pub fn performance(&self, niche: usize) -> Option<f64> {
        self.occupied
            .get(niche)
            .copied()
            .unwrap_or(false)
            .then(|| self.performance[niche])
    }

    /// Every elite, in fill order.
    pub fn elites(&self) -> impl Iterator<Item = Elite> + '_ {
        self.filled
            .iter()
            .map(|&n| self.elite(n as usize).expect("filled niches hold an elite"))
    }

    /// Performance statistics; percentiles interpolate linearly as numpy's do. Linear time
    /// (selection, not sorting): the engine computes them every generation.
    pub fn stats(&self) -> ArchiveStats {
        let mut values: Vec<f64> = self
            .filled
            .iter()
            .map(|&n| self.performance[n as usize])
            .collect();
        if values.is_empty() {
            let nan = f64::NAN;
            return ArchiveStats {
                size: 0,
                max: nan,
                mean: nan,
                median: nan,
                p5: nan,
                p95: nan,
                qd_score: 0.0,
            };
        }
        let sum: f64 = values.iter().sum();
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        ArchiveStats {
            size: values.len(),
            max,
            mean: sum / values.len() as f64,
            median: select_percentile(&mut values, 50.0),
            p5: select_percentile(&mut values, 5.0),
            p95: select_percentile(&mut values, 95.0),
            qd_score: sum,
        }
    }

    /// The reference text format (see the module documentation for the columns).
    pub fn to_text(&self) -> String {
        let mut out =
            String::with_capacity(self.len() * (1 + 2 * self.centroids.dim + self.genome_len) * 22);
        for &n in &self.filled {
            let n = n as usize;
            let _ = write!(out, "{:?} ", self.performance[n]);
            for v in self
                .centroids
                .centroid(n)
                .iter()
                .chain(self.descriptor(n))
                .chain(self.genome(n))
            {
                let _ = write!(out, "{v:?} ");
            }
            out.push('\n');
        }
        out
    }

    /// Writes the reference text format atomically.
    pub fn save_text(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_text().as_bytes())
    }

    /// The compact binary format: header (magic, version, sizes), the centroids, the elites in
    /// fill order, and an FNV-1a checksum of everything before it.
    pub fn to_binary(&self) -> Vec<u8> {
        let dim = self.centroids.dim;
        let mut out = Encoder::new(
            BINARY_MAGIC,
            BINARY_VERSION,
            32 + self.niches() * dim * 8 + self.len() * (4 + (1 + dim + self.genome_len) * 8),
        );
        out.u64(self.niches() as u64)
            .u64(dim as u64)
            .u64(self.genome_len as u64)
            .u64(self.len() as u64);
        for i in 0..self.niches() {
            for &v in self.centroids.centroid(i) {
                out.f64(v);
            }
        }
        for &n in &self.filled {
            out.u32(n);
            let n = n as usize;
            for &v in std::iter::once(&self.performance[n])
                .chain(self.descriptor(n))
                .chain(self.genome(n))
            {
                out.f64(v);
            }
        }
        out.finish()
    }

    /// Writes the binary format atomically.
    pub fn save_binary(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, &self.to_binary())
    }

    /// Parses the binary format, refusing a wrong magic, version, size or checksum.
    pub fn from_binary(bytes: &[u8], path: &str) -> Result<Archive, ArchiveError> {
        let bad = |why: &str| ArchiveError::Binary {
            path: path.to_string(),
            why: why.to_string(),
        };
        let mut r = codec::open(bytes, BINARY_MAGIC).map_err(|e| match e {
            FrameError::Foreign => bad("it does not start with the gaitmap archive header"),
            other => bad(&other.to_string()),
        })?;
        if r.version != BINARY_VERSION {
            return Err(bad(&format!(
                "format version {}, this build reads version {BINARY_VERSION}",
                r.version
            )));
        }
        let truncated = |_| bad("its sizes do not match its length");
        let mut sizes = [0usize; 4];
        for s in &mut sizes {
            *s = r.u64().map_err(truncated)? as usize;
        }
        let [k, dim, genome_len, count] = sizes;
        let expected = k
            .checked_mul(dim)
            .and_then(|c| c.checked_mul(8))
            .and_then(|c| {
                count
                    .checked_mul(4 + 8 * (1 + dim + genome_len))
                    .map(|e| c + e)
            });
        if k == 0 || dim == 0 || count > k || expected != Some(r.remaining()) {
            return Err(bad("its sizes do not match its length"));
        }
        // The sizes match the length: no read below can run past the end.
        fn f64s(r: &mut codec::Decoder, n: usize) -> Vec<f64> {
            (0..n).map(|_| r.f64().expect("sized above")).collect()
        }
        let flat = f64s(&mut r, k * dim);
        let mut archive = Archive::new(Arc::new(Centroids::new(flat, dim)), genome_len);
        for _ in 0..count {
            let niche = r.u32().expect("sized above") as usize;
            let mut values = f64s(&mut r, 1 + dim + genome_len);
            let genome = values.split_off(1 + dim);
            let performance = values[0];
            let descriptor = &values[1..];
            if niche >= k || archive.occupied[niche] {
                return Err(bad(
                    "an elite names a niche twice or one that does not exist",
                ));
            }
            archive.insert_in(niche, &genome, performance, descriptor);
        }
        Ok(archive)
    }
}

pub(crate) const BINARY_MAGIC: &[u8; 8] = b"GAITMAP\0";
const BINARY_VERSION: u32 = 1;

/// numpy's default percentile (linear interpolation between closest ranks), found by selection;
/// reorders `values`.
pub fn select_percentile(values: &mut [f64], q: f64) -> f64 {
    let rank = q / 100.0 * (values.len() - 1) as f64;
    let lo = rank.floor() as usize;
    let (_, &mut low, above) = values.select_nth_unstable_by(lo, f64::total_cmp);
    if rank == lo as f64 {
        return low;
    }
    let high = above.iter().copied().fold(f64::INFINITY, f64::min);
    low + (high - low) * (rank - lo as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qd::map_file::TextMap;
    use proptest::prelude::*;

    /// Inserts in the niche of `descriptor`, as the engine does after locating it.
    fn insert(a: &mut Archive, genome: &[f64], performance: f64, descriptor: &[f64]) -> Insertion {
        let niche = a.centroids().niche_of(descriptor);
        a.insert_in(niche, genome, performance, descriptor)
    }

    fn grid() -> Arc<Centroids> {
        // Four niches at the corners of a unit square's inner grid.
        Arc::new(Centroids::new(
            vec![0.25, 0.25, 0.75, 0.25, 0.25, 0.75, 0.75, 0.75],
            2,
        ))
    }

    #[test]
    fn one_elite_per_niche_and_never_a_worse_one() {
        let mut a = Archive::new(grid(), 3);
        assert_eq!(
            insert(&mut a, &[0.1, 0.2, 0.3], 1.0, &[0.2, 0.3]),
            Insertion::Added
        );
        assert_eq!(
            insert(&mut a, &[0.4, 0.5, 0.6], 1.0, &[0.3, 0.2]),
            Insertion::Rejected,
            "equal is not better"
        );
        assert_eq!(
            insert(&mut a, &[0.4, 0.5, 0.6], 0.5, &[0.1, 0.1]),
            Insertion::Rejected
        );
        assert_eq!(
            insert(&mut a, &[0.7, 0.8, 0.9], 2.0, &[0.1, 0.4]),
            Insertion::Replaced
        );
        assert_eq!(
            insert(&mut a, &[0.0; 3], -1.0, &[0.9, 0.9]),
            Insertion::Added
        );
        assert_eq!(a.len(), 2);
        let e = a.elite(0).unwrap();
        assert_eq!(
            (e.performance, e.genome, e.descriptor),
            (2.0, vec![0.7, 0.8, 0.9], vec![0.1, 0.4])
        );
        assert!(a.elite(1).is_none());
        assert_eq!(a.filled(), &[0, 3]);
    }

    #[test]
    fn stats_follow_numpy() {
        let mut a = Archive::new(grid(), 1);
        for (p, d) in [
            (1.0, [0.2, 0.2]),
            (4.0, [0.8, 0.2]),
            (2.0, [0.2, 0.8]),
            (3.0, [0.8, 0.8]),
        ] {
            insert(&mut a, &[0.5], p, &d);
        }
        let s = a.stats();
        // numpy: percentile([1,2,3,4], 5) = 1.15, 95 -> 3.85, median 2.5
        assert_eq!(
            (s.size, s.max, s.mean, s.median, s.qd_score),
            (4, 4.0, 2.5, 2.5, 10.0)
        );
        assert!((s.p5 - 1.15).abs() < 1e-12 && (s.p95 - 3.85).abs() < 1e-12);
    }

    #[test]
    fn binary_refuses_corruption() {
        let mut a = Archive::new(grid(), 2);
        insert(&mut a, &[0.3, 0.4], 0.7, &[0.6, 0.6]);
        let mut bytes = a.to_binary();
        let back = Archive::from_binary(&bytes, "a.bin").unwrap();
        assert_eq!(back.to_text(), a.to_text());
        bytes[20] ^= 1;
        let err = Archive::from_binary(&bytes, "a.bin")
            .unwrap_err()
            .to_string();
        assert!(err.contains("checksum does not match"), "{err}");
        let err = Archive::from_binary(b"hello", "a.bin")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("does not start with the gaitmap archive header"),
            "{err}"
        );
    }

    proptest! {
        #[test]
        fn text_and_binary_round_trip_every_f64(
            entries in prop::collection::vec((any::<f64>(), 0.0f64..1.0, 0.0f64..1.0, prop::array::uniform3(0.0f64..=1.0)), 1..30)
        ) {
            let mut a = Archive::new(grid(), 3);
            for (p, x, y, g) in &entries {
                if p.is_finite() {
                    insert(&mut a, g, *p, &[*x, *y]);
                }
            }
            let text = a.to_text();
            let map = TextMap::parse(&text, 2, "t").unwrap();
            if !a.is_empty() {
                let back = map.into_archive(grid());
                prop_assert_eq!(back.to_text(), text);
            }
            let bin = Archive::from_binary(&a.to_binary(), "b").unwrap();
            prop_assert_eq!(bin.to_text(), a.to_text());
            prop_assert_eq!(bin.filled(), a.filled());
        }
    }
}
