//! The CVT of the behaviour space: k-means centroids of uniform samples, a k-d tree to find a
//! descriptor's niche, and the centroid files (the reference `centroids_{k}_{dim}.dat` text format,
//! and a cache whose file name carries every parameter that changes the result).

mod centroids;
mod file;
pub mod kdtree;
pub mod kmeans;

pub use centroids::Centroids;
pub use file::{cache_path, reference_file_name, CentroidError};
pub use kdtree::KdTree;
pub use kmeans::{CvtParams, CvtProgress};
