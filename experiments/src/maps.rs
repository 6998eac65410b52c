//! The map-size experiment: R maps per size (seeds 1..R), each a `gaitmap-master run` in its
//! own run directory, run here one after another or submitted as cluster jobs; a map already
//! finished is skipped and one interrupted is resumed from its checkpoint. Then the quality
//! metrics across the maps of each size.

use crate::layout::ExperimentDir;
use anyhow::{bail, Context, Result};
use gaitmap_common::qd::quality::{self, MapQuality};
use gaitmap_rundir::summary::SUMMARY_FILE;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// Which maps to build.
#[derive(Clone, Debug)]
pub struct MapPlan {
    /// Map sizes (niches).
    pub sizes: Vec<usize>,
    /// Maps per size (seeds 1..=repeats).
    pub repeats: u64,
    /// Further flags for `gaitmap-master run` (a preset, a budget, workers, ...).
    pub run_flags: Vec<String>,
    /// Flags for `sbatch` or `qsub` before the script (tasks, wall time, partition, ...).
    pub job_flags: Vec<String>,
}

/// How the maps get built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Launcher {
    /// One after another on this machine.
    Local,
    /// `sbatch SCRIPT` per map.
    Slurm,
    /// `qsub SCRIPT` per map.
    Pbs,
}

/// What happened to one map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MapStep {
    /// Its summary existed: skipped.
    AlreadyFinished,
    /// Built here from the start.
    Built,
    /// An interrupted run, resumed here to the end.
    Resumed,
    /// Handed to the cluster (the scheduler's answer).
    Submitted(String),
}

/// The `gaitmap-master run` flags of map `seed` of size `niches` (without `--out`).
fn run_flags(plan: &MapPlan, niches: usize, seed: u64) -> Vec<String> {
    let mut flags = vec![
        "--niches".to_string(),
        niches.to_string(),
        "--seed".to_string(),
        seed.to_string(),
    ];
    flags.extend(plan.run_flags.iter().cloned());
    flags
}

/// The `gaitmap-master` arguments that build map `seed` of size `niches` in `dir`, or continue
/// it when the directory already holds a run. Both carry the same flags: `resume` refuses any
/// that would change the run, and keeps its worker flags (--listen, --no-http, ...).
pub fn master_args(dir: &Path, plan: &MapPlan, niches: usize, seed: u64) -> Vec<String> {
    let resuming = dir.join("config.toml").exists();
    let dir = dir.display().to_string();
    let mut args = if resuming {
        vec!["resume".to_string(), dir]
    } else {
        vec!["run".to_string(), "--out".to_string(), dir]
    };
    args.extend(run_flags(plan, niches, seed));
    args
}

/// The arguments of a job script (deploy/slurm/gaitmap.sbatch, deploy/pbs/gaitmap.pbs): the
/// run directory, then the run flags; the script itself resumes a directory that holds a run.
pub fn job_args(dir: &Path, plan: &MapPlan, niches: usize, seed: u64) -> Vec<String> {
    let mut args = vec![dir.display().to_string()];
    args.extend(run_flags(plan, niches, seed));
    args
}

/// Builds or submits every map of `plan` that is not finished, reporting each.
pub fn build(
    exp: &ExperimentDir,
    plan: &MapPlan,
    launcher: Launcher,
    master: &Path,
    script: &Path,
    report: &mut dyn FnMut(&str, &MapStep),
) -> Result<()> {
    std::fs::create_dir_all(exp.root.join("maps"))
        .with_context(|| format!("cannot create {}/maps", exp.root.display()))?;
    for &niches in &plan.sizes {
        for seed in 1..=plan.repeats {
            let dir = exp.map_dir(niches, seed);
            let name = format!("{niches}-seed{seed}");
            if dir.join(SUMMARY_FILE).exists() {
                report(&name, &MapStep::AlreadyFinished);
                continue;
            }
            let resuming = dir.join("config.toml").exists();
            let step = match launcher {
                Launcher::Local => {
                    let args = master_args(&dir, plan, niches, seed);
                    let status = Command::new(master)
                        .args(&args)
                        .status()
                        .with_context(|| format!("cannot start {}", master.display()))?;
                    if !status.success() {
                        bail!("gaitmap-master {} failed ({status})", args.join(" "));
                    }
                    if !dir.join(SUMMARY_FILE).exists() {
                        bail!(
                            "map {name} was interrupted; run the same command again to resume it"
                        );
                    }
                    if resuming {
                        MapStep::Resumed
                    } else {
                        MapStep::Built
                    }
                }
                Launcher::Slurm | Launcher::Pbs => {
                    let job = format!("gaitmap-{name}");
                    let mut command = match launcher {
                        Launcher::Slurm => {
                            let mut c = Command::new("sbatch");
                            c.args(["--job-name", &job])
                                .args(&plan.job_flags)
                                .arg(script)
                                .args(job_args(&dir, plan, niches, seed));
                            c
                        }
                        _ => {
                            // qsub passes no script arguments: the run goes in variables.
                            let args = job_args(&dir, plan, niches, seed);
                            let mut c = Command::new("qsub");
                            c.args(["-N", &job])
                                .args(&plan.job_flags)
                                .arg("-v")
                                .arg(format!(
                                    "GAITMAP_RUN_DIR={},GAITMAP_RUN_FLAGS={}",
                                    args[0],
                                    args[1..].join(" ")
                                ))
                                .arg(script);
                            c
                        }
                    };
                    let tool = command.get_program().to_string_lossy().into_owned();
                    let out = command.output().with_context(|| {
                        format!("cannot run {tool}: is the scheduler installed?")
                    })?;
                    if !out.status.success() {
                        bail!(
                            "{tool} refused map {name}: {}",
                            String::from_utf8_lossy(&out.stderr).trim()
                        );
                    }
                    MapStep::Submitted(String::from_utf8_lossy(&out.stdout).trim().to_string())
                }
            };
            report(&name, &step);
        }
    }
    Ok(())
}

/// The quality of every finished map, per size: `size,map,seed,<metrics>` as CSV.
pub fn quality_table(exp: &ExperimentDir) -> Result<(String, Vec<(usize, MapQuality)>)> {
    let maps = exp.finished_maps()?;
    if maps.is_empty() {
        bail!("{} has no finished map yet", exp.root.display());
    }
    let mut csv = String::from(
        "size,map,seed,global_performance,global_reliability,precision,coverage,qd_score\n",
    );
    let mut all = Vec::new();
    let mut sizes: Vec<usize> = maps.iter().map(|m| m.niches).collect();
    sizes.dedup();
    for size in sizes {
        let group: Vec<_> = maps.iter().filter(|m| m.niches == size).collect();
        let mut performances = Vec::new();
        for m in &group {
            performances.push(quality::niche_performances(&m.load()?));
        }
        let q = quality::map_quality(&performances)?;
        for (m, q) in group.iter().zip(q) {
            let _ = writeln!(
                csv,
                "{size},{},{},{:?},{:?},{:?},{:?},{:?}",
                m.name,
                m.seed,
                q.global_performance,
                q.global_reliability,
                q.precision,
                q.coverage,
                q.qd_score
            );
            all.push((size, q));
        }
    }
    Ok((csv, all))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_map_is_run_and_a_started_one_resumed() {
        let dir = std::env::temp_dir().join(format!("gaitmap-maps-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plan = MapPlan {
            sizes: vec![20_000],
            repeats: 2,
            run_flags: vec!["--preset".into(), "paper-20k".into()],
            job_flags: Vec::new(),
        };
        let d = dir.display().to_string();
        let flags = ["--niches", "20000", "--seed", "2", "--preset", "paper-20k"];
        let with = |head: &[&str]| -> Vec<String> {
            head.iter().chain(&flags).map(|s| s.to_string()).collect()
        };
        assert_eq!(
            master_args(&dir, &plan, 20_000, 2),
            with(&["run", "--out", &d])
        );
        assert_eq!(job_args(&dir, &plan, 20_000, 2), with(&[&d]));
        // A started run is resumed with the same flags (resume refuses any that change it).
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("config.toml"), "").unwrap();
        assert_eq!(master_args(&dir, &plan, 20_000, 2), with(&["resume", &d]));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
