//! Welch's t-test (two samples, unequal variances): t, the Welch-Satterthwaite degrees of
//! freedom, and the two-sided p value from Student's t distribution, computed with the
//! regularised incomplete beta function (a continued fraction) so no statistics crate is needed.

/// The outcome of a Welch test of sample a against sample b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Welch {
    /// Size of sample a.
    pub n_a: usize,
    /// Size of sample b.
    pub n_b: usize,
    /// Mean of a.
    pub mean_a: f64,
    /// Mean of b.
    pub mean_b: f64,
    /// Positive when a's mean is larger.
    pub t: f64,
    /// Welch-Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided.
    pub p: f64,
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// Welch's test; None when a sample has fewer than two values or both have no variance.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    // Compared value by value: a mean of equal values can be off by rounding, and its tiny
    // variance would give a meaningless t.
    let constant = |x: &[f64]| x.iter().all(|v| *v == x[0]);
    if constant(a) && constant(b) {
        return None;
    }
    let ((ma, va), (mb, vb)) = (mean_var(a), mean_var(b));
    let (sa, sb) = (va / a.len() as f64, vb / b.len() as f64);
    let t = (ma - mb) / (sa + sb).sqrt();
    let df =
        (sa + sb).powi(2) / (sa * sa / (a.len() as f64 - 1.0) + sb * sb / (b.len() as f64 - 1.0));
    Some(Welch {
        n_a: a.len(),
        n_b: b.len(),
        mean_a: ma,
        mean_b: mb,
        t,
        df,
        p: student_t_two_sided(t, df),
    })
}

/// P(|T| >= |t|) for Student's t with `df` degrees of freedom.
pub fn student_t_two_sided(t: f64, df: f64) -> f64 {
    incomplete_beta(df / 2.0, 0.5, df / (df + t * t))
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function I_x(a, b).
pub fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The continued fraction converges fast for x < (a + 1) / (a + b + 2); use symmetry otherwise.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_fraction(a, b, x) / a
    } else {
        1.0 - front * beta_fraction(b, a, 1.0 - x) / b
    }
}

/// The continued fraction of I_x(a, b) by the modified Lentz method.
fn beta_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adaptation::CaseRecord;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    // scipy 1.x: ttest_ind(A, B, equal_var=False), t.sf(12, 30) * 2.
    const SCIPY_T: f64 = 4.790770810139519;
    const SCIPY_DF: f64 = 10.371404688958505;
    const SCIPY_P: f64 = 0.0006623432472687945;
    const SCIPY_TINY: f64 = 5.580185415199261e-13;

    #[test]
    fn welch_matches_scipy() {
        let a = [0.21, 0.25, 0.19, 0.30, 0.27, 0.24];
        let b = [0.12, 0.18, 0.09, 0.15, 0.20, 0.11, 0.14, 0.16];
        let w = welch(&a, &b).unwrap();
        assert!(close(w.t, SCIPY_T, 1e-9), "t = {}", w.t);
        assert!(close(w.df, SCIPY_DF, 1e-9), "df = {}", w.df);
        assert!(close(w.p, SCIPY_P, 1e-7), "p = {}", w.p);
        assert!(welch(&[1.0], &b).is_none());
        assert!(welch(&[1.0, 1.0], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn tiny_p_values_stay_accurate() {
        assert!(close(student_t_two_sided(12.0, 30.0), SCIPY_TINY, 1e-6));
        assert!(close(student_t_two_sided(0.0, 5.0), 1.0, 1e-12));
        assert!(close(incomplete_beta(2.0, 3.0, 0.4), 0.5248, 1e-12));
    }

    fn record(kind: &str, niches: usize, scenario: &str, speed: f64) -> CaseRecord {
        CaseRecord {
            kind: serde_json::from_value(serde_json::Value::String(kind.into())).unwrap(),
            map: String::new(),
            niches,
            seed: 1,
            scenario: scenario.into(),
            failed_legs: String::new(),
            trials: (speed * 100.0).round() as usize,
            performance_m: speed * 5.0,
            speed_m_per_s: speed,
            best_niche: None,
            stop: String::new(),
        }
    }

    #[test]
    fn the_tripod_is_clipped_and_s1_to_s3_are_pooled_between_sizes() {
        let mut records = vec![
            record("tripod", 0, "S1", 0.15),
            record("tripod", 0, "S2", -0.014),
            record("tripod", 0, "S3", 0.09),
            record("tripod", 0, "S0", 0.28),
        ];
        for (i, scenario) in ["S1", "S2", "S3", "S4", "S0"].iter().enumerate() {
            records.push(record("adapted", 100, scenario, 0.40 + 0.01 * i as f64));
            records.push(record("adapted", 100, scenario, 0.42 + 0.01 * i as f64));
            records.push(record("adapted", 200, scenario, 0.30 + 0.02 * i as f64));
            records.push(record("adapted", 200, scenario, 0.33 + 0.02 * i as f64));
        }
        let rows = compare(&records, &[]);
        let row = |what: &str, scenario: &str, a: &str| {
            rows.iter()
                .find(|c| c.what == what && c.scenario == scenario && c.group_a == a)
                .and_then(|c| c.welch)
                .unwrap_or_else(|| panic!("no {what} {scenario} {a} row"))
        };
        let tripod = row("speed (m/s)", "S1-S4", "adapted 100");
        assert_eq!((tripod.n_a, tripod.n_b), (8, 3));
        assert!(close(tripod.mean_b, (0.15 + 0.0 + 0.09) / 3.0, 1e-12));
        let pooled = row("speed (m/s)", "S1-S3", "100");
        assert_eq!((pooled.n_a, pooled.n_b), (6, 6));
        assert!(close(pooled.mean_a, 0.42, 1e-12), "{}", pooled.mean_a);
        assert!(close(pooled.mean_b, 0.335, 1e-12), "{}", pooled.mean_b);
        assert_eq!(row("trials", "S4", "100").n_a, 2);
    }

    #[test]
    fn each_quality_measure_is_compared_between_sizes_one_value_a_map() {
        use gaitmap_common::qd::quality::MapQuality;
        let map = |size: usize, coverage: f64, precision: f64| {
            let quality = MapQuality {
                global_performance: 0.5,
                global_reliability: 0.8,
                precision,
                coverage,
                qd_score: 1.0,
            };
            (size, quality)
        };
        let quality = [
            map(100, 0.90, 0.7),
            map(100, 0.92, 0.9),
            map(100, 0.91, 0.8),
            map(200, 0.80, 0.75),
            map(200, 0.81, 0.85),
        ];
        let rows = compare(&[], &quality);
        let row = |what: &str| rows.iter().find(|c| c.what == what).unwrap().welch;
        let coverage = row("coverage").expect("the coverages vary");
        assert_eq!((coverage.n_a, coverage.n_b), (3, 2));
        assert!(close(coverage.mean_a, 0.91, 1e-12));
        assert!(close(coverage.mean_b, 0.805, 1e-12));
        assert!(coverage.p < 0.01, "{}", coverage.p);
        assert!(row("precision").unwrap().p > 0.5);
        // Values that vary in neither sample give no test rather than a made-up p.
        assert!(row("global performance").is_none());
        assert!(row("global reliability").is_none());
    }
}

/// One line of the statistics report.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The quantity compared, with its unit.
    pub what: String,
    /// The scenario or scenarios pooled.
    pub scenario: String,
    /// Sample a.
    pub group_a: String,
    /// Sample b.
    pub group_b: String,
    /// The test; none when a sample has fewer than two values or neither varies.
    pub welch: Option<Welch>,
}

/// A map-quality measure's name and how it is read from a map's quality.
type QualityMetric = (
    &'static str,
    fn(&gaitmap_common::qd::quality::MapQuality) -> f64,
);

/// The map-quality measures compared between sizes, one value per map: the paper tests global
/// performance; the others show whether its coverage, reliability and precision differences are
/// more than the spread between maps.
const QUALITY_METRICS: [QualityMetric; 4] = [
    ("global performance", |q| q.global_performance),
    ("coverage", |q| q.coverage),
    ("global reliability", |q| q.global_reliability),
    ("precision", |q| q.precision),
];

/// The paper's comparisons: adapted vs tripod speed per size (damaged cases, S1-S4 pooled),
/// and for each pair of sizes the map-quality measures, speed pooled over S1-S3 (the paper's
/// claim that the smaller maps adapt to faster gaits), then speed and trials per scenario.
pub fn compare(
    records: &[crate::adaptation::CaseRecord],
    quality: &[(usize, gaitmap_common::qd::quality::MapQuality)],
) -> Vec<Comparison> {
    use crate::adaptation::{CaseKind, CaseRecord};
    use gaitmap_common::hexapod::damage::Scenario;
    let mut sizes: Vec<usize> = records
        .iter()
        .filter(|r| r.kind == CaseKind::Adapted)
        .map(|r| r.niches)
        .chain(quality.iter().map(|q| q.0))
        .collect();
    sizes.sort();
    sizes.dedup();
    let pooled = |kind: CaseKind, size: usize, scenarios: &[&str], f: fn(&CaseRecord) -> f64| {
        records
            .iter()
            .filter(|r| r.kind == kind && (kind == CaseKind::Tripod || r.niches == size))
            .filter(|r| scenarios.contains(&r.scenario.as_str()))
            .map(f)
            .collect::<Vec<f64>>()
    };
    let damaged = Scenario::DAMAGED.map(|s| s.to_string());
    let damaged: Vec<&str> = damaged.iter().map(String::as_str).collect();
    let speed = CaseRecord::paper_speed as fn(&CaseRecord) -> f64;
    let trials = |r: &CaseRecord| r.trials as f64;
    let mut out = Vec::new();
    for &size in &sizes {
        out.push(Comparison {
            what: "speed (m/s)".into(),
            scenario: "S1-S4".into(),
            group_a: format!("adapted {size}"),
            group_b: "tripod".into(),
            welch: welch(
                &pooled(CaseKind::Adapted, size, &damaged, speed),
                &pooled(CaseKind::Tripod, 0, &damaged, speed),
            ),
        });
    }
    for (i, &a) in sizes.iter().enumerate() {
        for &b in &sizes[i + 1..] {
            for (what, metric) in QUALITY_METRICS {
                let of = |s: usize| -> Vec<f64> {
                    quality
                        .iter()
                        .filter(|q| q.0 == s)
                        .map(|q| metric(&q.1))
                        .collect()
                };
                out.push(Comparison {
                    what: what.into(),
                    scenario: String::new(),
                    group_a: format!("{a}"),
                    group_b: format!("{b}"),
                    welch: welch(&of(a), &of(b)),
                });
            }
            let by_size = |scenarios: &[&str], f: fn(&CaseRecord) -> f64| {
                welch(
                    &pooled(CaseKind::Adapted, a, scenarios, f),
                    &pooled(CaseKind::Adapted, b, scenarios, f),
                )
            };
            out.push(Comparison {
                what: "speed (m/s)".into(),
                scenario: "S1-S3".into(),
                group_a: format!("{a}"),
                group_b: format!("{b}"),
                welch: by_size(&damaged[..3], speed),
            });
            for &scenario in &damaged {
                for (what, f) in [("speed (m/s)", speed), ("trials", trials)] {
                    out.push(Comparison {
                        what: what.into(),
                        scenario: scenario.into(),
                        group_a: format!("{a}"),
                        group_b: format!("{b}"),
                        welch: by_size(&[scenario], f),
                    });
                }
            }
        }
    }
    out
}

/// How the rows of `stats.md` group the cases, printed under the table.
pub const GROUPING_NOTE: &str = "\
Groupings: every value is one damage combination on one map (the tripod: one combination).
* `adapted N` vs `tripod`, S1-S4: the best speed M-BOA found on the N-niche maps, over all 21
  damaged combinations (one or two legs) and all maps, against the tripod over the same 21.
* `global performance`, `coverage`, `global reliability`, `precision`: one value per map
  (global performance is the best speed / 0.5 m/s).
* A scenario `S1-S3` between sizes: the combinations of S1, S2 and S3 pooled, the paper's
  comparison for the smaller maps adapting to faster gaits.
* A single scenario between sizes: only that scenario's combinations, on every map of each size.
The tripod's speeds are clipped at 0 as in the paper's tables (raw values in the adaptation
directory's `cases.csv`); the adapted speeds are as measured.
";

/// The comparisons as CSV and as a Markdown table.
pub fn render(comparisons: &[Comparison]) -> (String, String) {
    use std::fmt::Write as _;
    let mut csv = String::from("what,scenario,group_a,group_b,n_a,n_b,mean_a,mean_b,t,df,p\n");
    let mut md = String::from(
        "| compared | scenario | a | b | n a | n b | mean a | mean b | t | df | p (two-sided) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in comparisons {
        match &c.welch {
            Some(w) => {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{},{},{:?},{:?},{:?},{:?},{:?}",
                    c.what,
                    c.scenario,
                    c.group_a,
                    c.group_b,
                    w.n_a,
                    w.n_b,
                    w.mean_a,
                    w.mean_b,
                    w.t,
                    w.df,
                    w.p
                );
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.1} | {:.3e} |",
                    c.what,
                    c.scenario,
                    c.group_a,
                    c.group_b,
                    w.n_a,
                    w.n_b,
                    w.mean_a,
                    w.mean_b,
                    w.t,
                    w.df,
                    w.p
                );
            }
            None => {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},,,,,,,",
                    c.what, c.scenario, c.group_a, c.group_b
                );
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | too few values or no variance | | | | | | |",
                    c.what, c.scenario, c.group_a, c.group_b
                );
            }
        }
    }
    (csv, md)
}
