//! The wire's size limits, which both sides of every service enforce.

/// The largest evaluation-service message either side accepts, bytes (a lease of 64 chunks of
/// 10 genomes is about 170 kB).
pub const MAX_EVALUATION_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// The largest archive-service message a client accepts, bytes (a whole 40,000-niche map).
pub const MAX_ARCHIVE_MESSAGE_BYTES: usize = 16 * 1024 * 1024;

/// The most genomes one `Evaluate` call may carry (2.6 MB of hexapod genomes); a client
/// splits a larger batch into calls of this size.
pub const MAX_GENOMES_PER_BATCH: usize = 10_000;

/// The largest batch-service message either side accepts, bytes.
pub const MAX_BATCH_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// The most chunks one call may lease or submit; a worker never holds more.
pub const MAX_CHUNKS_PER_CALL: u32 = 1024;
