//! The centroids of a CVT and the niche of a descriptor (the nearest centroid, by the k-d tree).

use super::kdtree::KdTree;
use super::kmeans::{self, CvtParams, CvtProgress};

/// The centroids of a CVT, with their k-d tree.
#[derive(Clone, Debug)]
pub struct Centroids {
    /// Dimension of the behaviour space.
    pub dim: usize,
    tree: KdTree,
}

impl Centroids {
    /// Wraps flat centroid coordinates.
    pub fn new(flat: Vec<f64>, dim: usize) -> Centroids {
        Centroids {
            dim,
            tree: KdTree::new(flat, dim),
        }
    }

    /// Number of niches.
    pub fn len(&self) -> usize {
        self.tree.len()
    }

    /// Whether there is no niche.
    pub fn is_empty(&self) -> bool {
        self.tree.is_empty()
    }

    /// Centroid of niche `i`.
    pub fn centroid(&self, i: usize) -> &[f64] {
        self.tree.point(i)
    }

    /// The niche whose centroid is nearest to `descriptor`.
    pub fn niche_of(&self, descriptor: &[f64]) -> usize {
        self.tree.nearest(descriptor).0
    }

    /// The k-d tree over the centroids.
    pub fn tree(&self) -> &KdTree {
        &self.tree
    }

    /// Computes the centroids of `params`.
    pub fn compute(
        params: CvtParams,
        threads: usize,
        progress: &mut dyn FnMut(CvtProgress),
    ) -> Centroids {
        Centroids::new(kmeans::compute(params, threads, progress), params.dim)
    }
}
