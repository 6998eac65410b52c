//! The gaitmap gRPC contract: generated messages, clients and servers of the evaluation and
//! archive services (see `gaitmap.proto` for what each call means), the bearer token, and how a
//! client reaches a master (plain or TLS with a pinned CA). It knows nothing of robots or maps,
//! so building it never builds the physics.

#![warn(missing_docs)]

#[allow(clippy::all, missing_docs)]
mod generated {
    tonic::include_proto!("gaitmap.v1");
}
pub use generated::*;

mod access;
mod limits;
pub mod token;

pub use access::{endpoint, AccessError, Authorized, BearerToken, ClientAccess};
pub use limits::{
    MAX_ARCHIVE_MESSAGE_BYTES, MAX_BATCH_MESSAGE_BYTES, MAX_CHUNKS_PER_CALL,
    MAX_EVALUATION_MESSAGE_BYTES, MAX_GENOMES_PER_BATCH,
};

/// The version of the evaluation calls this build speaks (`JoinRequest.protocol`). Raise it with
/// any change an older worker or master would misread; 0 on the wire means version 1, which
/// predates the field.
pub const PROTOCOL_VERSION: u32 = 4;
