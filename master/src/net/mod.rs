//! The master on the network: the gRPC services (evaluation for workers, archive for clients,
//! batches for outside optimizers), the server that runs them beside the synchronous run loop,
//! who may call them, the HTTP endpoints, what those read (a run's map or a map file with what
//! its run directory says), the open-file limit, asking a running master for its status, and
//! the work's results and walk settings as the wire carries them.

pub mod archive;
pub mod auth;
pub mod batches;
pub mod evaluation;
pub mod http;
pub mod open_files;
pub mod server;
pub mod source;
pub mod status;
pub mod wire;
