//! The gaitmap gRPC contract: generated messages, clients and servers of the evaluation and
//! archive services (see `gaitmap.proto` for what each call means), and how a client reaches a
//! master (plain or TLS with a pinned CA).

#[allow(clippy::all, missing_docs)]
mod generated {
    tonic::include_proto!("gaitmap.v1");
}
pub use generated::*;

/// The version of the evaluation calls this build speaks (`JoinRequest.protocol`). Raise it with
/// any change an older worker or master would misread; 0 on the wire means version 1, which
/// predates the field.
pub const PROTOCOL_VERSION: u32 = 2;

use tonic::metadata::{Ascii, MetadataValue};
use tonic::transport::{Certificate, ClientTlsConfig, Endpoint};

/// What a client needs to reach a master: the bearer token (from `GAITMAP_TOKEN` or a file) and
/// the pinned CA certificate for `https://` addresses.
#[derive(Clone, Debug, Default)]
pub struct ClientAccess {
    pub token: BearerToken,
    pub ca_pem: Option<Vec<u8>>,
}

impl ClientAccess {
    /// Reads the token (`token_file`, else the environment) and the CA certificate, if given.
    pub fn load(
        token_file: Option<&std::path::Path>,
        tls_ca: Option<&std::path::Path>,
    ) -> Result<ClientAccess, String> {
        let token = gaitmap_common::token::Token::load(token_file)?;
        let ca_pem =
            match tls_ca {
                Some(path) => Some(std::fs::read(path).map_err(|e| {
                    format!("cannot read the CA certificate {}: {e}", path.display())
                })?),
                None => None,
            };
        Ok(ClientAccess {
            token: BearerToken::new(token.map(|t| t.header()))?,
            ca_pem,
        })
    }

    /// The endpoint of the master at `url` with this access's TLS settings.
    pub fn endpoint(&self, url: &str) -> Result<Endpoint, String> {
        endpoint(url, self.ca_pem.clone())
    }

    /// A client of the archive service of the master at `url`, connected.
    pub async fn archive_client(
        &self,
        url: &str,
    ) -> Result<
        archive_client::ArchiveClient<
            tonic::service::interceptor::InterceptedService<tonic::transport::Channel, BearerToken>,
        >,
        String,
    > {
        let channel = self
            .endpoint(url)?
            .connect()
            .await
            .map_err(|e| format!("cannot reach the master at {url}: {e}"))?;
        Ok(
            archive_client::ArchiveClient::with_interceptor(channel, self.token.clone())
                .max_decoding_message_size(16 * 1024 * 1024),
        )
    }
}

/// Puts the master's bearer token (an `authorization` header value) on every call of a client,
/// or nothing when the master needs none.
#[derive(Clone, Debug, Default)]
pub struct BearerToken(Option<MetadataValue<Ascii>>);

impl BearerToken {
    /// The interceptor for `header` (as `Token::header` gives it).
    pub fn new(header: Option<String>) -> Result<BearerToken, String> {
        match header {
            None => Ok(BearerToken(None)),
            Some(h) => h
                .parse()
                .map(|v| BearerToken(Some(v)))
                .map_err(|_| "the token is not a valid header value".to_string()),
        }
    }
}

impl tonic::service::Interceptor for BearerToken {
    fn call(
        &mut self,
        mut request: tonic::Request<()>,
    ) -> Result<tonic::Request<()>, tonic::Status> {
        if let Some(value) = &self.0 {
            request
                .metadata_mut()
                .insert("authorization", value.clone());
        }
        Ok(request)
    }
}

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
