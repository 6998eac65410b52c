//! Who may use the master's services: the bearer token every call must carry (compared in
//! constant time), the rule that a master reachable beyond loopback needs one, and the TLS
//! identity it serves with.

use anyhow::{Context, Result};
use gaitmap_proto::token::Token;
use std::net::SocketAddr;

/// A TLS identity read from PEM files.
#[derive(Clone)]
pub struct Tls {
    /// The certificate chain, PEM.
    pub certificate: Vec<u8>,
    /// The private key, PEM.
    pub key: Vec<u8>,
}

impl Tls {
    /// Reads the certificate chain and private key (PEM).
    pub fn load(certificate: &std::path::Path, key: &std::path::Path) -> Result<Tls> {
        let read = |p: &std::path::Path, what: &str| {
            std::fs::read(p).with_context(|| format!("cannot read the TLS {what} {}", p.display()))
        };
        Ok(Tls {
            certificate: read(certificate, "certificate")?,
            key: read(key, "key")?,
        })
    }
}

/// Who may connect and how: the token every call must carry and the TLS identity, if any.
#[derive(Clone, Default)]
pub struct Access {
    /// The token every call must carry; None lets anyone call (loopback or --insecure).
    pub token: Option<Token>,
    /// The identity to serve TLS with; None serves plain HTTP/2.
    pub tls: Option<Tls>,
}

/// Refuses calls whose `authorization` header does not carry the run's token (when it has one).
#[derive(Clone)]
pub struct RequireToken(pub Option<Token>);

impl tonic::service::Interceptor for RequireToken {
    fn call(&mut self, request: tonic::Request<()>) -> Result<tonic::Request<()>, tonic::Status> {
        let Some(token) = &self.0 else {
            return Ok(request);
        };
        let presented = request
            .metadata()
            .get("authorization")
            .and_then(|v| v.to_str().ok())
            .unwrap_or_default();
        if token.accepts(presented) {
            Ok(request)
        } else {
            Err(tonic::Status::unauthenticated(
                "missing or wrong token: set GAITMAP_TOKEN or --token-file to the master's token",
            ))
        }
    }
}

/// Refuses to serve beyond loopback without a token unless the user said `insecure`.
pub fn check_exposure(addr: SocketAddr, token: Option<&Token>, insecure: bool) -> Result<()> {
    if !addr.ip().is_loopback() && token.is_none() && !insecure {
        anyhow::bail!(
            "refusing to listen on {addr} without a token: anyone who can reach it could feed the run; \
             set GAITMAP_TOKEN or --token-file, or pass --insecure on a trusted network"
        );
    }
    Ok(())
}
