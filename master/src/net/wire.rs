//! Work between the wire and the domain: a chunk's results as a worker sent them become a map's
//! results or an outside batch's walks, and a batch's walk travels as the wire's settings.

use gaitmap_common::qd::engine::Results;
use gaitmap_common::sim::walk::{Walk, Walks};
use gaitmap_proto as pb;

/// A chunk's results as a worker sent them, to be taken by the work they are for.
pub struct SentResults(pub pb::ChunkResults);

/// A map's chunk: performances and descriptors.
impl From<SentResults> for Results {
    fn from(SentResults(chunk): SentResults) -> Results {
        Results {
            performance: chunk.performance,
            descriptors: chunk.descriptors,
        }
    }
}

/// An outside batch's chunk: how each walk ended too.
impl From<SentResults> for Walks {
    fn from(SentResults(chunk): SentResults) -> Walks {
        Walks {
            performance: chunk.performance,
            descriptors: chunk.descriptors,
            // A negative ending is no ending: the work's check refuses it.
            endings: chunk
                .endings
                .into_iter()
                .map(|e| usize::try_from(e).unwrap_or(usize::MAX))
                .collect(),
            stop_steps: chunk.stop_steps,
        }
    }
}

/// `walk` as the settings a chunk carries.
pub fn walk_settings(walk: &Walk) -> pb::WalkSettings {
    pb::WalkSettings {
        failed_legs: walk.failed.legs().into_iter().map(|l| l as u32).collect(),
        duration_s: walk.duration,
    }
}
