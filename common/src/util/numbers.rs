//! Lines of whitespace-separated numbers, as the reference tools write centroids, maps and logs
//! (Python float reprs, exponents, trailing spaces).

/// A token of a number line that does not parse (the token).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not a number")]
pub struct NotANumber(pub String);

/// The numbers of one line, or which token is not a number.
pub fn parse_line(line: &str) -> Result<Vec<f64>, NotANumber> {
    line.split_whitespace()
        .map(|token| {
            token
                .parse::<f64>()
                .map_err(|_| NotANumber(token.to_string()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_reprs_and_trailing_spaces() {
        assert_eq!(
            parse_line("1.0 1e-05 -0.25 \t"),
            Ok(vec![1.0, 1e-05, -0.25])
        );
        assert_eq!(parse_line("0.5 x"), Err(NotANumber("x".to_string())));
        assert_eq!(parse_line("  "), Ok(vec![]));
    }
}
