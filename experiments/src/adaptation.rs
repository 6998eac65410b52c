//! The adaptation experiment: M-BOA on every finished map for the intact robot (S0) and each of
//! the 21 damage combinations (22 cases per map), and the reference tripod under each, spread
//! over all cores. Each case is appended to `adaptation/records.jsonl` (in
//! `adaptation-cully2015/` for that preset) and synced as soon as it is done, so an interrupted
//! experiment skips its finished cases when run again. The
//! records then give a tidy CSV and the reference layout: per size, one row per combination and
//! one column per map.

use crate::layout::{ExperimentDir, FinishedMap};
use anyhow::{Context, Result};
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::mboa::driver::{self, SimRunner};
use gaitmap_common::mboa::{AdaptationMap, MboaSettings, Preset};
use gaitmap_common::sim::{SimSettings, Simulator};
use gaitmap_common::util::jsonl::{self, Appender};
use gaitmap_common::util::parallel::map_on_cores;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;

/// What a case measured: an adapted gait, or the reference tripod.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CaseKind {
    /// M-BOA's best gait on one map.
    Adapted,
    /// The tripod, the paper's baseline.
    Tripod,
}

impl std::fmt::Display for CaseKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CaseKind::Adapted => "adapted",
            CaseKind::Tripod => "tripod",
        })
    }
}

/// One finished case: M-BOA on one map under one damage, or the tripod under one damage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseRecord {
    /// What was measured.
    pub kind: CaseKind,
    /// The map's name (`{niches}-seed{seed}`); empty for the tripod.
    pub map: String,
    /// The map's niches (0 for the tripod).
    pub niches: usize,
    /// The map's seed (0 for the tripod).
    pub seed: u64,
    /// S0 to S4.
    pub scenario: String,
    /// `1,4` or `none`.
    pub failed_legs: String,
    /// Trials M-BOA used (0 for the tripod).
    pub trials: usize,
    /// The best trial's distance (the tripod's), m per trial (5 s in the paper).
    pub performance_m: f64,
    /// The same as a speed.
    pub speed_m_per_s: f64,
    /// The niche of the best gait (none for the tripod).
    pub best_niche: Option<u32>,
    /// Why M-BOA stopped, as the stop reason's tag (empty for the tripod).
    pub stop: String,
}

impl CaseRecord {
    /// The speed as the paper's tables report it: the tripod's clipped at zero (a tripod that
    /// drifts backwards under damage is listed as 0), adapted gaits as measured. The record keeps
    /// the raw value; figures, the tripod table and the Welch tests use this one.
    pub fn paper_speed(&self) -> f64 {
        self.as_in_the_paper(self.speed_m_per_s)
    }

    /// The distance per trial as the paper's tables report it (see [`Self::paper_speed`]).
    pub fn paper_performance_m(&self) -> f64 {
        self.as_in_the_paper(self.performance_m)
    }

    fn as_in_the_paper(&self, value: f64) -> f64 {
        if self.kind == CaseKind::Tripod {
            value.max(0.0)
        } else {
            value
        }
    }

    fn key(&self) -> (CaseKind, String, String) {
        (self.kind, self.map.clone(), self.failed_legs.clone())
    }
}

/// The intact robot and every damage combination, with its scenario: S0 to S4, 22 cases.
pub fn combinations() -> Vec<(Scenario, FailedLegs)> {
    Scenario::ALL
        .iter()
        .flat_map(|&s| s.combinations().into_iter().map(move |f| (s, f)))
        .collect()
}

enum Case<'a> {
    Tripod(Scenario, FailedLegs),
    Adapted(&'a FinishedMap, usize, Scenario, FailedLegs),
}

/// Reads the records so far; a line torn by an interruption is dropped (and cut off the file,
/// so new records are appended after whole ones).
pub fn read_records(path: &Path) -> Result<Vec<CaseRecord>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    Ok(jsonl::read_repairing(path, "a case record")?.records)
}

/// Runs every case not yet recorded with M-BOA preset `preset` (into its own directory), on
/// `threads` threads; returns how many cases ran and how many were already done.
pub fn run(
    exp: &ExperimentDir,
    preset: Preset,
    threads: usize,
    progress: &(dyn Fn(&CaseRecord) + Sync),
) -> Result<(usize, usize)> {
    let maps = exp.finished_maps()?;
    // Trials last as long as the maps' evaluations (5 s in the paper), so predictions and
    // measurements share units.
    let Some(duration) = maps.first().map(|m| m.duration) else {
        anyhow::bail!("{} has no finished map yet", exp.root.display());
    };
    if let Some(m) = maps.iter().find(|m| m.duration != duration) {
        anyhow::bail!(
            "map {} was built with {} s evaluations, {} with {duration} s: an experiment's maps must share one",
            m.name,
            m.duration,
            maps[0].name
        );
    }
    let loaded: Vec<AdaptationMap> = maps
        .iter()
        .map(|m| {
            m.adaptation_map()
                .with_context(|| format!("cannot load map {}", m.name))
        })
        .collect::<Result<_>>()?;
    let settings = MboaSettings::preset(preset);
    let dir = exp.adaptation_dir(preset);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = exp.adaptation_records(preset);
    let existing = read_records(&path)?;
    let done: HashSet<_> = existing.iter().map(CaseRecord::key).collect();

    let mut cases = Vec::new();
    for (scenario, failed) in combinations() {
        cases.push(Case::Tripod(scenario, failed));
    }
    for (i, m) in maps.iter().enumerate() {
        for (scenario, failed) in combinations() {
            cases.push(Case::Adapted(m, i, scenario, failed));
        }
    }
    let key = |c: &Case| match c {
        Case::Tripod(_, f) => (CaseKind::Tripod, String::new(), f.to_string()),
        Case::Adapted(m, _, _, f) => (CaseKind::Adapted, m.name.clone(), f.to_string()),
    };
    let todo: Vec<Case> = cases
        .into_iter()
        .filter(|c| !done.contains(&key(c)))
        .collect();
    let log = Appender::open(&path).with_context(|| format!("cannot open {}", path.display()))?;
    let log = Mutex::new(log);
    let sim = Simulator::new(SimSettings {
        duration,
        ..SimSettings::default()
    })?;
    let results = map_on_cores(&todo, threads, |case| -> Result<()> {
        let record = match *case {
            Case::Tripod(scenario, failed) => {
                let p = sim.trial(&ReferenceGait::Tripod.genome().0, &failed);
                CaseRecord {
                    kind: CaseKind::Tripod,
                    map: String::new(),
                    niches: 0,
                    seed: 0,
                    scenario: scenario.to_string(),
                    failed_legs: failed.to_string(),
                    trials: 0,
                    performance_m: p,
                    speed_m_per_s: p / duration,
                    best_niche: None,
                    stop: String::new(),
                }
            }
            Case::Adapted(m, i, scenario, failed) => {
                let map = &loaded[i];
                let mut runner = SimRunner {
                    sim: sim.clone(),
                    failed,
                };
                let (mboa, stop) = driver::simulate(map, settings, &mut runner)?;
                let best = *mboa.best().expect("a finished search has a trial");
                CaseRecord {
                    kind: CaseKind::Adapted,
                    map: m.name.clone(),
                    niches: m.niches,
                    seed: m.seed,
                    scenario: scenario.to_string(),
                    failed_legs: failed.to_string(),
                    trials: mboa.trials().len(),
                    performance_m: best.measured,
                    speed_m_per_s: best.measured / duration,
                    best_niche: Some(best.niche),
                    stop: stop.kind().to_string(),
                }
            }
        };
        log.lock()
            .unwrap_or_else(|p| p.into_inner())
            .append(&record)?;
        progress(&record);
        Ok(())
    });
    let ran = results.len();
    results.into_iter().collect::<Result<Vec<()>>>()?;
    write_tables(&dir, &path)?;
    Ok((ran, existing.len()))
}

/// Writes `cases.csv`, `performance_tripod.dat` (the tripod's distance per combination,
/// clipped at zero as in the paper) and, per size, `trials_{size}.dat` and
/// `performance_{size}.dat` from the records in `records`, into the adaptation directory `dir`.
fn write_tables(dir: &Path, records: &Path) -> Result<()> {
    let mut records = read_records(records)?;
    let order: Vec<String> = combinations().iter().map(|(_, f)| f.to_string()).collect();
    let rank = |f: &str| order.iter().position(|o| o == f).unwrap_or(usize::MAX);
    records.sort_by(|a, b| {
        (&a.kind, a.niches, a.seed, rank(&a.failed_legs)).cmp(&(
            &b.kind,
            b.niches,
            b.seed,
            rank(&b.failed_legs),
        ))
    });
    let mut csv = String::from(
        "kind,map,niches,seed,scenario,failed_legs,trials,performance_m,speed_m_per_s,best_niche,stop\n",
    );
    for r in &records {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},\"{}\",{},{:?},{:?},{},{}",
            r.kind,
            r.map,
            r.niches,
            r.seed,
            r.scenario,
            r.failed_legs,
            r.trials,
            r.performance_m,
            r.speed_m_per_s,
            r.best_niche.map_or(String::new(), |n| n.to_string()),
            r.stop
        );
    }
    gaitmap_common::util::files::write_atomic(&dir.join("cases.csv"), csv.as_bytes())?;
    let mut tripod = format!(
        "# distance of the tripod per 5-s trial, m, clipped at 0 as in the paper's tables (raw values in cases.csv): one row per damage combination ({})\n",
        order.join(" ")
    );
    for f in &order {
        let clipped = records
            .iter()
            .find(|r| r.kind == CaseKind::Tripod && &r.failed_legs == f)
            .map_or("nan".to_string(), |r| {
                format!("{:?}", r.paper_performance_m())
            });
        let _ = writeln!(tripod, "{clipped}");
    }
    gaitmap_common::util::files::write_atomic(
        &dir.join("performance_tripod.dat"),
        tripod.as_bytes(),
    )?;
    let mut sizes: Vec<usize> = records
        .iter()
        .filter(|r| r.kind == CaseKind::Adapted)
        .map(|r| r.niches)
        .collect();
    sizes.sort();
    sizes.dedup();
    for size in sizes {
        let mut seeds: Vec<u64> = records
            .iter()
            .filter(|r| r.kind == CaseKind::Adapted && r.niches == size)
            .map(|r| r.seed)
            .collect();
        seeds.sort();
        seeds.dedup();
        for (what, value) in [
            (
                "trials",
                (|r: &CaseRecord| r.trials.to_string()) as fn(&CaseRecord) -> String,
            ),
            ("performance", |r: &CaseRecord| {
                format!("{:?}", r.performance_m)
            }),
        ] {
            let mut table = format!(
                "# {what} of M-BOA on the {size}-niche maps: one row per damage combination ({}), one column per map (seeds {})\n",
                order.join(" "),
                seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(" ")
            );
            for f in &order {
                let row: Vec<String> = seeds
                    .iter()
                    .map(|&s| {
                        records
                            .iter()
                            .find(|r| {
                                r.kind == CaseKind::Adapted
                                    && r.niches == size
                                    && r.seed == s
                                    && &r.failed_legs == f
                            })
                            .map_or("nan".to_string(), value)
                    })
                    .collect();
                let _ = writeln!(table, "{}", row.join(" "));
            }
            gaitmap_common::util::files::write_atomic(
                &dir.join(format!("{what}_{size}.dat")),
                table.as_bytes(),
            )?;
        }
    }
    Ok(())
}
