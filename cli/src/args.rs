//! What the command lines share: clap parsers for durations and the thread count.

/// The threads to use: `requested`, else every core the process may run on; at least 1.
pub fn threads(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// A clap value parser for a positive, finite number of seconds.
pub fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a positive number of seconds")),
    }
}

/// A clap value parser for a finite number of seconds, 0 allowed.
pub fn non_negative_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a number of seconds (0 or more)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_parsers_accept_what_they_name_and_nothing_else() {
        assert_eq!(positive_seconds("2.5"), Ok(2.5));
        assert!(positive_seconds("0").is_err());
        assert!(positive_seconds("-1").is_err());
        assert!(positive_seconds("inf").is_err());
        assert!(positive_seconds("soon").is_err());
        assert_eq!(non_negative_seconds("0"), Ok(0.0));
        assert!(non_negative_seconds("-0.5").is_err());
        assert!(non_negative_seconds("NaN").is_err());
    }

    #[test]
    fn threads_is_what_was_asked_and_never_zero() {
        assert_eq!(threads(Some(3)), 3);
        assert_eq!(threads(Some(0)), 1);
        assert!(threads(None) >= 1);
    }
}
