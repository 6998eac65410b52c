//! Map quality across R maps of one size (the paper's metrics): global performance, global
//! reliability, precision and coverage, plus the QD-score; and progress series read back from
//! the reference per-generation logs. Performances are m per 5 s; speeds are performance / 5.

use crate::qd::archive::Archive;
use std::fmt::Write as _;

/// Seconds per evaluation the performances are measured over.
pub const EVALUATION_SECONDS: f64 = 5.0;
/// Speed that scores a global performance of 1, m/s.
pub const REFERENCE_SPEED: f64 = 0.5;

/// The quality of one map relative to the other maps of its size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapQuality {
    /// Best speed in the map / 0.5 m/s.
    pub global_performance: f64,
    /// Mean over the niches any map filled with performance > 0 of f_m(c) / M(c) (empty = 0).
    pub global_reliability: f64,
    /// The same mean over only those of these niches this map filled.
    pub precision: f64,
    /// Share of all niches holding performance > 0.
    pub coverage: f64,
    /// Sum of the elites' performances.
    pub qd_score: f64,
}

/// Per-niche performances of one map (None = empty), all maps over the same CVT.
pub type NichePerformances = Vec<Option<f64>>;

/// The per-niche performances of an archive.
pub fn niche_performances(archive: &Archive) -> NichePerformances {
    (0..archive.niches())
        .map(|n| archive.performance(n))
        .collect()
}

/// Why maps cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the maps do not have the same number of niches: compare maps of one size")]
pub struct MixedSizes;

/// Computes every map's quality; all maps must have the same number of niches.
pub fn map_quality(maps: &[NichePerformances]) -> Result<Vec<MapQuality>, MixedSizes> {
    let k = maps.first().map_or(0, Vec::len);
    if maps.iter().any(|m| m.len() != k) {
        return Err(MixedSizes);
    }
    // M(c) over the maps, and C*: niches some map filled with performance > 0.
    let best: Vec<Option<f64>> = (0..k)
        .map(|c| {
            maps.iter()
                .filter_map(|m| m[c])
                .fold(None, |acc: Option<f64>, p| {
                    Some(acc.map_or(p, |a| a.max(p)))
                })
        })
        .collect();
    let star: Vec<usize> = (0..k)
        .filter(|&c| best[c].is_some_and(|p| p > 0.0))
        .collect();
    Ok(maps
        .iter()
        .map(|m| {
            let max = m
                .iter()
                .flatten()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            let ratios: Vec<Option<f64>> = star
                .iter()
                .map(|&c| m[c].map(|p| p / best[c].expect("in C*")))
                .collect();
            let filled: Vec<f64> = ratios.iter().flatten().copied().collect();
            MapQuality {
                global_performance: if max.is_finite() {
                    max / EVALUATION_SECONDS / REFERENCE_SPEED
                } else {
                    0.0
                },
                global_reliability: mean(
                    &ratios.iter().map(|r| r.unwrap_or(0.0)).collect::<Vec<_>>(),
                ),
                precision: mean(&filled),
                coverage: m.iter().filter(|p| p.is_some_and(|p| p > 0.0)).count() as f64
                    / k.max(1) as f64,
                qd_score: m.iter().flatten().sum(),
            }
        })
        .collect())
}

fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// CSV of named maps' quality: `map,global_performance,global_reliability,precision,coverage,qd_score`.
pub fn quality_csv(names: &[String], quality: &[MapQuality]) -> String {
    let mut out =
        String::from("map,global_performance,global_reliability,precision,coverage,qd_score\n");
    for (name, q) in names.iter().zip(quality) {
        let _ = writeln!(
            out,
            "{name},{:?},{:?},{:?},{:?},{:?}",
            q.global_performance, q.global_reliability, q.precision, q.coverage, q.qd_score
        );
    }
    out
}

/// One line of the reference log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogEntry {
    /// Evaluations so far.
    pub evaluations: u64,
    /// Filled niches.
    pub archive_size: usize,
    /// Best performance.
    pub max: f64,
    /// Mean performance.
    pub mean: f64,
    /// Median performance.
    pub median: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 95th percentile.
    pub p95: f64,
}

/// A line of a reference log that is not one.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("log {path}, line {line}: {why}")]
pub struct LogError {
    /// The log file.
    pub path: String,
    /// The line, from 1.
    pub line: usize,
    /// What is wrong with it.
    pub why: String,
}

/// Parses a reference log (`n_evals archive_size max mean median p5 p95` per line).
pub fn parse_log(text: &str, path: &str) -> Result<Vec<LogEntry>, LogError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, line)| {
            let err = |why: &str| LogError {
                path: path.to_string(),
                line: n + 1,
                why: why.to_string(),
            };
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() != 7 {
                return Err(err(&format!(
                    "{} fields, expected 7 (n_evals archive_size max mean median p5 p95)",
                    f.len()
                )));
            }
            let num = |i: usize| {
                f[i].parse::<f64>()
                    .map_err(|_| err(&format!("{:?} is not a number", f[i])))
            };
            let int = |i: usize| {
                // numpy may have written counts as floats ("2390.0").
                let v = num(i)?;
                if v >= 0.0 && v.fract() == 0.0 {
                    Ok(v)
                } else {
                    Err(err(&format!("{:?} is not a count", f[i])))
                }
            };
            Ok(LogEntry {
                evaluations: int(0)? as u64,
                archive_size: int(1)? as usize,
                max: num(2)?,
                mean: num(3)?,
                median: num(4)?,
                p5: num(5)?,
                p95: num(6)?,
            })
        })
        .collect()
}

/// Progress CSV of one map from its log: `evaluations,max_speed,mean_speed,coverage`, where
/// coverage is the share of the `niches` holding an elite.
pub fn progress_csv(log: &[LogEntry], niches: usize) -> String {
    let mut out = String::from("evaluations,max_speed_m_per_s,mean_speed_m_per_s,filled_share\n");
    for e in log {
        let _ = writeln!(
            out,
            "{},{:?},{:?},{:?}",
            e.evaluations,
            e.max / EVALUATION_SECONDS,
            e.mean / EVALUATION_SECONDS,
            e.archive_size as f64 / niches as f64
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_on_hand_made_maps() {
        // Four niches, two maps.
        let a = vec![Some(2.0), Some(1.0), None, Some(-0.5)];
        let b = vec![Some(1.0), None, Some(0.5), None];
        let q = map_quality(&[a, b]).unwrap();
        // C* = {0, 1, 2}; M = [2, 1, 0.5].
        assert_eq!(q[0].global_performance, 2.0 / 5.0 / 0.5);
        assert!((q[0].global_reliability - (1.0 + 1.0 + 0.0) / 3.0).abs() < 1e-12);
        assert_eq!(q[0].precision, 1.0);
        assert_eq!(
            q[0].coverage, 0.5,
            "the negative niche is filled but not covered"
        );
        assert_eq!(q[0].qd_score, 2.5);
        assert!((q[1].global_reliability - (0.5 + 0.0 + 1.0) / 3.0).abs() < 1e-12);
        assert_eq!(q[1].precision, 0.75);
        assert_eq!(q[1].coverage, 0.5);
        assert!(map_quality(&[vec![None], vec![None, None]]).is_err());
    }

    #[test]
    fn logs_parse_and_become_progress_series() {
        let text = "2390 2390 1.2 0.1 0.05 0.0 0.4\n4780.0 3100 1.5 0.2 0.1 -0.01 0.6\n";
        let log = parse_log(text, "log.dat").unwrap();
        assert_eq!(log[1].evaluations, 4780);
        let csv = progress_csv(&log, 10_000);
        assert_eq!(csv.lines().nth(2).unwrap(), "4780,0.3,0.04,0.31");
        let err = parse_log("1 2 3\n", "log.dat").unwrap_err();
        assert_eq!(err.to_string(), "log log.dat, line 1: 3 fields, expected 7 (n_evals archive_size max mean median p5 p95)");
    }
}
