//! The shared bearer token that authenticates workers and clients: read from the `GAITMAP_TOKEN`
//! environment variable or from a file (never from a command-line argument, which other users
//! of the machine can read), and compared in constant time.

use std::path::Path;

/// The environment variable holding the token.
pub const TOKEN_ENV: &str = "GAITMAP_TOKEN";

/// Why no usable token could be read.
#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    /// The token file cannot be read.
    #[error("cannot read the token file {path}: {source}")]
    Unreadable {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The token is too short or holds spaces or control characters.
    #[error("the token must be at least 16 printable characters without spaces")]
    Weak,
}

/// A bearer token.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(String);

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Token(<redacted>)")
    }
}

impl Token {
    /// The token from `file` if given, else from `GAITMAP_TOKEN`, else none.
    pub fn load(file: Option<&Path>) -> Result<Option<Token>, TokenError> {
        let text = match file {
            Some(path) => {
                std::fs::read_to_string(path).map_err(|source| TokenError::Unreadable {
                    path: path.display().to_string(),
                    source,
                })?
            }
            None => match std::env::var(TOKEN_ENV) {
                Ok(text) => text,
                Err(_) => return Ok(None),
            },
        };
        Token::new(&text).map(Some)
    }

    /// The token `text` (surrounding whitespace dropped): at least 16 printable characters
    /// without spaces.
    pub fn new(text: &str) -> Result<Token, TokenError> {
        let token = text.trim();
        if token.len() < 16 || !token.chars().all(|c| c.is_ascii_graphic()) {
            return Err(TokenError::Weak);
        }
        Ok(Token(token.to_string()))
    }

    /// The value of an `authorization` header carrying this token.
    pub fn header(&self) -> String {
        format!("Bearer {}", self.0)
    }

    /// Whether an `authorization` header value carries this token (constant time in its content).
    pub fn accepts(&self, header: &str) -> bool {
        let Some(presented) = header.strip_prefix("Bearer ") else {
            return false;
        };
        constant_time_eq(presented.as_bytes(), self.0.as_bytes())
    }
}

/// Compares without stopping at the first difference, so timing does not reveal a prefix.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        diff |= (a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0)) as usize;
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_only_its_own_bearer_header() {
        let t = Token("0123456789abcdef".into());
        assert!(t.accepts("Bearer 0123456789abcdef"));
        assert!(!t.accepts("Bearer 0123456789abcdeF"));
        assert!(!t.accepts("Bearer 0123456789abcde"));
        assert!(!t.accepts("0123456789abcdef"));
        assert!(!t.accepts("Bearer 0123456789abcdef0"));
        assert_eq!(format!("{t:?}"), "Token(<redacted>)");
    }

    #[test]
    fn files_are_trimmed_and_weak_tokens_refused() {
        let dir = std::env::temp_dir().join(format!("gaitmap-token-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good");
        std::fs::write(&good, "s3cret-token-of-length\n").unwrap();
        assert!(Token::load(Some(&good))
            .unwrap()
            .unwrap()
            .accepts("Bearer s3cret-token-of-length"));
        let weak = dir.join("weak");
        std::fs::write(&weak, "short").unwrap();
        assert!(Token::load(Some(&weak))
            .unwrap_err()
            .to_string()
            .contains("at least 16"));
        assert!(Token::load(Some(&dir.join("missing")))
            .unwrap_err()
            .to_string()
            .starts_with("cannot read the token file"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
