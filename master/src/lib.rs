//! gaitmap-master's library: everything the binary does, so that its `main` only parses the
//! command line and calls in here. A run (`run`) drives the CVT-MAP-Elites engine and hands
//! generations to the coordinator, which leases their chunks (`dispatch`) to in-process and
//! remote workers; `work` says what the chunks are (a map's offspring, an outside batch); `net` has the services on the network, `launch` puts them around each of
//! the master's jobs (a run, a finished map, the evaluation backend); `batch_queue` walks an
//! outside optimizer's genomes on the same workers; `cli` is the command line.

#![warn(missing_docs)]

pub mod batch_queue;
pub mod cli;
pub mod coordinator;
pub mod dispatch;
pub mod launch;
pub mod net;
pub mod run;
pub mod work;
