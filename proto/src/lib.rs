//! The gaitmap gRPC contract: generated messages, clients and servers of the evaluation and
//! archive services (see `gaitmap.proto` for what each call means).

#![allow(clippy::all, missing_docs)]

tonic::include_proto!("gaitmap.v1");
