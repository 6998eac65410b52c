//! Which figures an experiment gets, from its files: progress from the maps' logs, quality box
//! plots from the quality table, adaptation box plots from the case records, and for any gait its
//! gait diagram and path.

use crate::adaptation::{self, CaseKind, CaseRecord};
use crate::figures::{
    self, BoxGroup, BoxPanel, BoxesFigure, GaitDiagram, PathFigure, ProgressFigure, SizeSeries,
};
use crate::layout::{preset_name, preset_suffix, ExperimentDir, PRESETS};
use anyhow::{Context, Result};
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::mboa::Preset;
use gaitmap_common::qd::quality::{self, MapQuality};
use gaitmap_common::sim::{Mode, SimSettings, Simulator};
use std::path::{Path, PathBuf};

/// The sizes present, ascending.
fn sizes_of(values: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut s: Vec<usize> = values.collect();
    s.sort();
    s.dedup();
    s
}

/// Progress of every finished map, one band per size.
pub fn progress_figure(exp: &ExperimentDir) -> Result<ProgressFigure> {
    let maps = exp.finished_maps()?;
    let mut sizes = Vec::new();
    for niches in sizes_of(maps.iter().map(|m| m.niches)) {
        let mut logs = Vec::new();
        let mut duration = 5.0;
        for m in maps.iter().filter(|m| m.niches == niches) {
            duration = m.duration;
            let path = m.dir.join("log.dat");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            logs.push(quality::parse_log(&text, &path.display().to_string())?);
        }
        sizes.push(SizeSeries {
            niches,
            duration,
            logs,
        });
    }
    Ok(ProgressFigure { sizes })
}

/// Box plots of the four quality metrics, one box per size.
pub fn quality_figure(quality: &[(usize, MapQuality)]) -> BoxesFigure {
    let sizes = sizes_of(quality.iter().map(|q| q.0));
    type Metric = fn(&MapQuality) -> f64;
    let metrics: [(&str, &str, Metric); 4] = [
        ("Global performance", "best speed / 0.5 m/s", |q| {
            q.global_performance
        }),
        ("Global reliability", "mean of f/f_max over niches", |q| {
            q.global_reliability
        }),
        ("Precision", "mean of f/f_max over filled niches", |q| {
            q.precision
        }),
        ("Coverage", "share of niches with speed > 0", |q| q.coverage),
    ];
    BoxesFigure {
        title: format!("Map quality over {} maps", quality.len()),
        panels: metrics
            .iter()
            .map(|(title, y, f)| BoxPanel {
                title: title.to_string(),
                y_label: y.to_string(),
                categories: vec![String::new()],
                groups: sizes
                    .iter()
                    .map(|&s| BoxGroup {
                        label: format!("{s} niches"),
                        values: vec![quality
                            .iter()
                            .filter(|q| q.0 == s)
                            .map(|q| f(&q.1))
                            .collect()],
                    })
                    .collect(),
                markers: None,
            })
            .collect(),
    }
}

/// Box plots of adapted speed (with the tripod's mean speed marked) and of trials, per scenario
/// and size.
pub fn adaptation_figures(records: &[CaseRecord], preset: Preset) -> (BoxesFigure, BoxesFigure) {
    let scenarios: Vec<String> = Scenario::ALL.iter().map(|s| s.to_string()).collect();
    let sizes = sizes_of(
        records
            .iter()
            .filter(|r| r.kind == CaseKind::Adapted)
            .map(|r| r.niches),
    );
    let groups = |f: fn(&CaseRecord) -> f64| -> Vec<BoxGroup> {
        sizes
            .iter()
            .map(|&s| BoxGroup {
                label: format!("{s} niches"),
                values: scenarios
                    .iter()
                    .map(|sc| {
                        records
                            .iter()
                            .filter(|r| {
                                r.kind == CaseKind::Adapted && r.niches == s && &r.scenario == sc
                            })
                            .map(f)
                            .collect()
                    })
                    .collect(),
            })
            .collect()
    };
    let tripod: Vec<Option<f64>> = scenarios
        .iter()
        .map(|sc| {
            let v: Vec<f64> = records
                .iter()
                .filter(|r| r.kind == CaseKind::Tripod && &r.scenario == sc)
                .map(CaseRecord::paper_speed)
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect();
    let speed = BoxesFigure {
        title: format!(
            "Speed after adaptation with M-BOA ({}), per failure scenario",
            preset_name(preset)
        ),
        panels: vec![BoxPanel {
            title: "best gait found (S0 none, S1 one leg, S2-S4 two legs)".into(),
            y_label: "speed (m/s)".into(),
            categories: scenarios.clone(),
            groups: groups(|r| r.speed_m_per_s),
            markers: Some(("tripod, mean speed (clipped at 0)".into(), tripod)),
        }],
    };
    let trials = BoxesFigure {
        title: format!(
            "Trials M-BOA ({}) needed, per failure scenario",
            preset_name(preset)
        ),
        panels: vec![BoxPanel {
            title: "trials until the stop rule".into(),
            y_label: "trials".into(),
            categories: scenarios.clone(),
            groups: groups(|r| r.trials as f64),
            markers: None,
        }],
    };
    (speed, trials)
}

/// Every figure of an experiment, written to its figures/ directory; returns the files.
pub fn experiment_figures(exp: &ExperimentDir) -> Result<Vec<PathBuf>> {
    let dir = exp.figures_dir();
    let mut written = figures::save(&progress_figure(exp)?, &dir.join("progress"))?;
    let (_, quality) = crate::maps::quality_table(exp)?;
    written.extend(figures::save(
        &quality_figure(&quality),
        &dir.join("quality"),
    )?);
    let mut adapted = false;
    for preset in PRESETS {
        let records = adaptation::read_records(&exp.adaptation_records(preset))?;
        if records.is_empty() {
            continue;
        }
        adapted = true;
        let (speed, trials) = adaptation_figures(&records, preset);
        let suffix = preset_suffix(preset);
        written.extend(figures::save(
            &speed,
            &dir.join(format!("adaptation_speed{suffix}")),
        )?);
        written.extend(figures::save(
            &trials,
            &dir.join(format!("adaptation_trials{suffix}")),
        )?);
    }
    if !adapted {
        eprintln!("no adaptation records yet: the adaptation figures are left out");
    }
    Ok(written)
}

/// The gait diagram and the path of `genome` walking (damaged when `failed` has legs), written
/// as `{stem}_diagram` and `{stem}_path`.
pub fn gait_figures(
    genome: &Genome,
    label: &str,
    failed: FailedLegs,
    duration: f64,
    stem: &Path,
) -> Result<Vec<PathBuf>> {
    let sim = Simulator::new(SimSettings {
        duration,
        ..SimSettings::default()
    })?;
    let mode = Mode::Damaged { failed: failed.0 };
    let (mut contacts, mut path) = (Vec::new(), Vec::new());
    let evaluation = sim.evaluate_traced(genome, mode, |step| {
        contacts.push(step.feet);
        path.push((step.position[0], step.position[1]));
    });
    if let gaitmap_common::sim::Termination::Infeasible(why) = &evaluation.termination {
        anyhow::bail!("the gait is infeasible: {why}");
    }
    let damage = match failed.legs().len() {
        0 => "intact robot".to_string(),
        1 => format!("leg {failed} failed"),
        _ => format!("legs {failed} failed"),
    };
    let speed = evaluation.performance / duration;
    let dt = duration / contacts.len().max(1) as f64;
    let diagram = GaitDiagram {
        title: format!("Gait diagram: {label}, {damage}, {speed:.3} m/s"),
        dt,
        contacts,
        failed: failed.0,
    };
    let top = PathFigure {
        title: format!("Body path seen from above: {label}, {damage}, {duration} s"),
        path,
    };
    let file = stem
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "gait".into());
    let mut written = figures::save(&diagram, &stem.with_file_name(format!("{file}_diagram")))?;
    written.extend(figures::save(
        &top,
        &stem.with_file_name(format!("{file}_path")),
    )?);
    Ok(written)
}
