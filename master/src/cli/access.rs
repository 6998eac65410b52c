//! The flags that decide who may call a serving master (`run --listen`, `resume --listen`,
//! `serve`): the token file, the exposure override, and the TLS identity.

use crate::net::auth::{self, Access};
use anyhow::Result;
use clap::Args;
use gaitmap_proto::token::Token;
use std::net::SocketAddr;
use std::path::PathBuf;

/// Who may call the services, as flags.
#[derive(Args)]
pub struct AccessArgs {
    /// A file holding the bearer token workers and clients must present (default: the
    /// GAITMAP_TOKEN environment variable; the token is never taken from the command line).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Allow listening beyond loopback without a token (only on a network you trust).
    #[arg(long)]
    insecure: bool,
    /// The server's TLS certificate chain (PEM); with --tls-key, clients must use https://.
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// The server's TLS private key (PEM).
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
}

impl AccessArgs {
    /// The token and TLS identity, refusing to listen on `listen` beyond loopback without a
    /// token unless `--insecure` says so.
    pub fn load(&self, listen: Option<SocketAddr>) -> Result<Access> {
        let token = Token::load(self.token_file.as_deref())?;
        if let Some(addr) = listen {
            auth::check_exposure(addr, token.as_ref(), self.insecure)?;
        }
        let tls = match (&self.tls_cert, &self.tls_key) {
            (Some(cert), Some(key)) => Some(auth::Tls::load(cert, key)?),
            _ => None,
        };
        Ok(Access { token, tls })
    }
}
