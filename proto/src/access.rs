//! How a client reaches a master: the bearer token on every call, and the endpoint, plain or
//! TLS with a pinned CA certificate.

use crate::limits::{MAX_ARCHIVE_MESSAGE_BYTES, MAX_BATCH_MESSAGE_BYTES};
use crate::token::Token;
use crate::{archive_client, batches_client};
use tonic::metadata::{Ascii, MetadataValue};
use tonic::transport::{Certificate, ClientTlsConfig, Endpoint};

/// Why a client cannot reach a master.
#[derive(Debug, thiserror::Error)]
pub enum AccessError {
    /// The token could not be read.
    #[error(transparent)]
    Token(#[from] crate::token::TokenError),
    /// The CA certificate file cannot be read.
    #[error("cannot read the CA certificate {path}: {source}")]
    CaUnreadable {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The token holds characters a header cannot carry.
    #[error("the token is not a valid header value")]
    HeaderValue,
    /// The address does not parse.
    #[error("{0:?} is not a master address (e.g. http://host:50051)")]
    Address(String),
    /// TLS was asked for without a CA, or a CA was given for a plain address.
    #[error("{0}")]
    TlsMismatch(String),
    /// The TLS settings were refused.
    #[error("the TLS settings for {url} are not usable: {source}")]
    Tls {
        /// The master's address.
        url: String,
        /// What the TLS layer said.
        source: tonic::transport::Error,
    },
    /// The connection failed.
    #[error("cannot reach the master at {url}: {source}")]
    Unreachable {
        /// The master's address.
        url: String,
        /// What the transport said.
        source: tonic::transport::Error,
    },
}

/// What a client needs to reach a master: the bearer token (from `GAITMAP_TOKEN` or a file) and
/// the pinned CA certificate for `https://` addresses.
#[derive(Clone, Debug, Default)]
pub struct ClientAccess {
    /// What goes in every call's `authorization` header.
    pub token: BearerToken,
    /// The CA certificate (PEM) that signed the master's, for `https://`.
    pub ca_pem: Option<Vec<u8>>,
}

impl ClientAccess {
    /// Reads the token (`token_file`, else the environment) and the CA certificate, if given.
    pub fn load(
        token_file: Option<&std::path::Path>,
        tls_ca: Option<&std::path::Path>,
    ) -> Result<ClientAccess, AccessError> {
        ClientAccess::new(Token::load(token_file)?, tls_ca)
    }

    /// `token` (none for a master without one) and the CA certificate file, if given.
    pub fn new(
        token: Option<Token>,
        tls_ca: Option<&std::path::Path>,
    ) -> Result<ClientAccess, AccessError> {
        let ca_pem = match tls_ca {
            Some(path) => {
                Some(
                    std::fs::read(path).map_err(|source| AccessError::CaUnreadable {
                        path: path.display().to_string(),
                        source,
                    })?,
                )
            }
            None => None,
        };
        Ok(ClientAccess {
            token: BearerToken::new(token.map(|t| t.header()))?,
            ca_pem,
        })
    }

    /// The endpoint of the master at `url` with this access's TLS settings.
    pub fn endpoint(&self, url: &str) -> Result<Endpoint, AccessError> {
        endpoint(url, self.ca_pem.clone())
    }

    /// A connection to the master at `url`.
    async fn connect(&self, url: &str) -> Result<tonic::transport::Channel, AccessError> {
        self.endpoint(url)?
            .connect()
            .await
            .map_err(|source| AccessError::Unreachable {
                url: url.to_string(),
                source,
            })
    }

    /// A client of the archive service of the master at `url`, connected.
    pub async fn archive_client(
        &self,
        url: &str,
    ) -> Result<archive_client::ArchiveClient<Authorized>, AccessError> {
        let channel = self.connect(url).await?;
        Ok(
            archive_client::ArchiveClient::with_interceptor(channel, self.token.clone())
                .max_decoding_message_size(MAX_ARCHIVE_MESSAGE_BYTES),
        )
    }

    /// A client of the batch service of the master at `url`, connected.
    pub async fn batches_client(
        &self,
        url: &str,
    ) -> Result<batches_client::BatchesClient<Authorized>, AccessError> {
        let channel = self.connect(url).await?;
        Ok(
            batches_client::BatchesClient::with_interceptor(channel, self.token.clone())
                .max_decoding_message_size(MAX_BATCH_MESSAGE_BYTES)
                .max_encoding_message_size(MAX_BATCH_MESSAGE_BYTES),
        )
    }
}

/// A channel whose every call carries the master's bearer token.
pub type Authorized =
    tonic::service::interceptor::InterceptedService<tonic::transport::Channel, BearerToken>;

/// Puts the master's bearer token (an `authorization` header value) on every call of a client,
/// or nothing when the master needs none.
#[derive(Clone, Debug, Default)]
pub struct BearerToken(Option<MetadataValue<Ascii>>);

impl BearerToken {
    /// The interceptor for `header` (as `Token::header` gives it).
    pub fn new(header: Option<String>) -> Result<BearerToken, AccessError> {
        match header {
            None => Ok(BearerToken(None)),
            Some(h) => h
                .parse()
                .map(|v| BearerToken(Some(v)))
                .map_err(|_| AccessError::HeaderValue),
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
pub fn endpoint(url: &str, ca_pem: Option<Vec<u8>>) -> Result<Endpoint, AccessError> {
    let endpoint = Endpoint::from_shared(url.to_string())
        .map_err(|_| AccessError::Address(url.to_string()))?
        .tcp_nodelay(true);
    match (url.starts_with("https://"), ca_pem) {
        (true, Some(pem)) => endpoint
            .tls_config(ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem)))
            .map_err(|source| AccessError::Tls {
                url: url.to_string(),
                source,
            }),
        (true, None) => Err(AccessError::TlsMismatch(format!(
            "{url} uses TLS: give the CA certificate that signed the master's with --tls-ca"
        ))),
        (false, Some(_)) => Err(AccessError::TlsMismatch(format!(
            "--tls-ca was given but {url} is not https://"
        ))),
        (false, None) => Ok(endpoint),
    }
}
