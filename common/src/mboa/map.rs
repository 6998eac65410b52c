//! The map as M-BOA sees it: the elites in a fixed order (a candidate is an index), with their
//! niches, performances, coordinates and genomes, from an archive or a reference text map.

use crate::qd::archive::Archive;

/// The elites of a map as M-BOA needs them, in a fixed order (candidate indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdaptationMap {
    /// Dimension of the descriptors.
    pub dim: usize,
    /// Genes per genome.
    pub genome_len: usize,
    /// The niche number of each candidate (as in its map file or archive).
    pub niches: Vec<u32>,
    /// Map performance (m per 5-s evaluation).
    pub performance: Vec<f64>,
    /// Flat niche centroids, `dim` each.
    pub centroids: Vec<f64>,
    /// Flat measured descriptors, `dim` each.
    pub descriptors: Vec<f64>,
    /// Flat genomes, `genome_len` each.
    pub genomes: Vec<f64>,
}

impl AdaptationMap {
    /// An empty map for `dim`-D descriptors and `genome_len` genes.
    pub fn new(dim: usize, genome_len: usize) -> AdaptationMap {
        AdaptationMap {
            dim,
            genome_len,
            ..AdaptationMap::default()
        }
    }

    /// Adds one elite.
    pub fn push(
        &mut self,
        niche: u32,
        performance: f64,
        centroid: &[f64],
        descriptor: &[f64],
        genome: &[f64],
    ) {
        self.niches.push(niche);
        self.performance.push(performance);
        self.centroids.extend_from_slice(centroid);
        self.descriptors.extend_from_slice(descriptor);
        self.genomes.extend_from_slice(genome);
    }

    /// Every elite of an archive, by niche number.
    pub fn from_archive(archive: &Archive) -> AdaptationMap {
        let centroids = archive.centroids();
        let mut map = AdaptationMap::new(centroids.dim, archive.genome_len());
        let mut elites: Vec<_> = archive.elites().collect();
        elites.sort_by_key(|e| e.niche);
        for e in elites {
            map.push(
                e.niche as u32,
                e.performance,
                centroids.centroid(e.niche),
                &e.descriptor,
                &e.genome,
            );
        }
        map
    }

    /// Number of elites.
    pub fn len(&self) -> usize {
        self.performance.len()
    }

    /// Whether the map has no elite.
    pub fn is_empty(&self) -> bool {
        self.performance.is_empty()
    }

    /// Candidate `i`'s genome.
    pub fn genome(&self, i: usize) -> &[f64] {
        &self.genomes[i * self.genome_len..(i + 1) * self.genome_len]
    }

    /// A hash of the whole map (niches, performances, coordinates, genomes), so a resumed
    /// session can tell it is adapting with the same map.
    pub fn hash(&self) -> u64 {
        let mut h = crate::util::hash::Fnv1a::new();
        for n in &self.niches {
            h.write(&n.to_le_bytes());
        }
        for v in [
            &self.performance,
            &self.centroids,
            &self.descriptors,
            &self.genomes,
        ] {
            for x in v.iter() {
                h.write(&x.to_le_bytes());
            }
        }
        h.finish()
    }

    /// The candidate holding niche `niche`, if any.
    pub fn candidate_of(&self, niche: u32) -> Option<usize> {
        self.niches.iter().position(|&n| n == niche)
    }
}
