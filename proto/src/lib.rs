//! The gaitmap gRPC contract: generated messages, clients and servers of the evaluation and
//! archive services (see `gaitmap.proto` for what each call means), and how a client reaches a
//! master (plain or TLS with a pinned CA).

#[allow(clippy::all, missing_docs)]
mod generated {
    tonic::include_proto!("gaitmap.v1");
}
pub use generated::*;

use tonic::transport::{Certificate, ClientTlsConfig, Endpoint};

/// The endpoint of a master at `url`: `http://host:port`, or `https://host:port` with the PEM
/// certificate of the CA that signed the master's certificate.
pub fn endpoint(url: &str, ca_pem: Option<Vec<u8>>) -> Result<Endpoint, String> {
    let endpoint = Endpoint::from_shared(url.to_string())
        .map_err(|_| format!("{url:?} is not a master address (e.g. http://host:50051)"))?
        .tcp_nodelay(true);
    match (url.starts_with("https://"), ca_pem) {
        (true, Some(pem)) => endpoint
            .tls_config(ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem)))
            .map_err(|e| format!("the TLS settings for {url} are not usable: {e}")),
        (true, None) => Err(format!(
            "{url} uses TLS: give the CA certificate that signed the master's with --tls-ca"
        )),
        (false, Some(_)) => Err(format!("--tls-ca was given but {url} is not https://")),
        (false, None) => Ok(endpoint),
    }
}
