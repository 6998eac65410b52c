//! Evaluators: the hexapod simulator on a thread pool, and instant analytic tasks (Rastrigin and
//! the planar arm of the QD literature) for fast tests and benchmarks of everything around it.

use crate::hexapod::genome::{Genome, GENOME_LEN};
use crate::hexapod::robot::{ModelError, LEG_COUNT};
use crate::qd::engine::{Evaluator, Results};
use crate::sim::{Mode, SimSettings, Simulator};
use crate::util::parallel::map_on_cores;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// What a map-building run evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// The simulated hexapod (32 genes, 6-D duty-factor descriptor).
    Hexapod,
    /// Rastrigin over 32 genes with a 6-D descriptor, instant.
    Rastrigin,
    /// A 10-joint planar arm with a 2-D descriptor, instant.
    Arm,
}

impl Task {
    /// Every task.
    pub const ALL: [Task; 3] = [Task::Hexapod, Task::Rastrigin, Task::Arm];

    /// The name used in configs, flags and the protocol.
    pub fn name(self) -> &'static str {
        match self {
            Task::Hexapod => "hexapod",
            Task::Rastrigin => "rastrigin",
            Task::Arm => "arm",
        }
    }

    /// Genes per genome.
    pub fn genome_len(self) -> usize {
        match self {
            Task::Hexapod | Task::Rastrigin => GENOME_LEN,
            Task::Arm => 10,
        }
    }

    /// Values per descriptor.
    pub fn descriptor_dim(self) -> usize {
        match self {
            Task::Hexapod | Task::Rastrigin => LEG_COUNT,
            Task::Arm => 2,
        }
    }

    /// The task's evaluator on `threads` threads; `duration` is the hexapod's walking time, s.
    pub fn evaluator(
        self,
        duration: f64,
        threads: usize,
    ) -> Result<Box<dyn Evaluator + Send>, ModelError> {
        Ok(match self {
            Task::Hexapod => {
                let simulator = Simulator::new(SimSettings {
                    duration,
                    ..SimSettings::default()
                })?;
                Box::new(LocalSimulator { simulator, threads })
            }
            Task::Rastrigin => Box::new(Rastrigin {
                genome_len: GENOME_LEN,
                descriptor_dim: LEG_COUNT,
            }),
            Task::Arm => Box::new(PlanarArm { joints: 10 }),
        })
    }
}

/// A task name that names no task (the name).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown task {0:?}: the tasks are hexapod, rastrigin, arm")]
pub struct UnknownTask(pub String);

impl std::str::FromStr for Task {
    type Err = UnknownTask;
    fn from_str(name: &str) -> Result<Task, UnknownTask> {
        Task::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| UnknownTask(name.to_string()))
    }
}

/// Rastrigin on [-5.12, 5.12]^n (genes scaled from [0, 1]), negated so higher is better
/// (maximum 0 at the centre); the descriptor is the first `descriptor_dim` genes.
#[derive(Clone, Copy, Debug)]
pub struct Rastrigin {
    /// Genes per genome.
    pub genome_len: usize,
    /// Leading genes that form the descriptor.
    pub descriptor_dim: usize,
}

impl Rastrigin {
    fn one(&self, genome: &[f64]) -> f64 {
        -genome
            .iter()
            .map(|g| {
                let x = g * 10.24 - 5.12;
                x * x - 10.0 * (TAU * x).cos() + 10.0
            })
            .sum::<f64>()
    }
}

impl Evaluator for Rastrigin {
    fn genome_len(&self) -> usize {
        self.genome_len
    }
    fn descriptor_dim(&self) -> usize {
        self.descriptor_dim
    }
    fn evaluate(&self, genomes: &[f64]) -> Results {
        let mut results = Results::default();
        for genome in genomes.chunks(self.genome_len) {
            results.performance.push(self.one(genome));
            results
                .descriptors
                .extend_from_slice(&genome[..self.descriptor_dim]);
        }
        results
    }
}

/// A planar arm of `joints` unit-free links of total length 1: genes are joint angles in
/// [-pi, pi]; performance is minus the angles' variance (smooth arms are better); the descriptor
/// is the gripper position scaled to [0, 1]^2.
#[derive(Clone, Copy, Debug)]
pub struct PlanarArm {
    /// Links of the arm (genes per genome).
    pub joints: usize,
}

impl Evaluator for PlanarArm {
    fn genome_len(&self) -> usize {
        self.joints
    }
    fn descriptor_dim(&self) -> usize {
        2
    }
    fn evaluate(&self, genomes: &[f64]) -> Results {
        let mut results = Results::default();
        let link = 1.0 / self.joints as f64;
        for genome in genomes.chunks(self.joints) {
            let angles: Vec<f64> = genome.iter().map(|g| (g - 0.5) * TAU).collect();
            let mean = angles.iter().sum::<f64>() / angles.len() as f64;
            let variance =
                angles.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / angles.len() as f64;
            let (mut x, mut y, mut heading) = (0.0, 0.0, 0.0);
            for a in &angles {
                heading += a;
                x += link * heading.cos();
                y += link * heading.sin();
            }
            results.performance.push(-variance / (PI * PI));
            results
                .descriptors
                .extend_from_slice(&[(x + 1.0) / 2.0, (y + 1.0) / 2.0]);
        }
        results
    }
}

/// The hexapod's map-building evaluation on `threads` threads (one world per evaluation).
pub struct LocalSimulator {
    /// What evaluates one genome.
    pub simulator: Simulator,
    /// Evaluations run at once.
    pub threads: usize,
}

impl Evaluator for LocalSimulator {
    fn genome_len(&self) -> usize {
        GENOME_LEN
    }
    fn descriptor_dim(&self) -> usize {
        LEG_COUNT
    }
    fn evaluate(&self, genomes: &[f64]) -> Results {
        let genomes: Vec<&[f64]> = genomes.chunks_exact(GENOME_LEN).collect();
        let evaluations = map_on_cores(&genomes, self.threads, |genes| {
            let genes: [f64; GENOME_LEN] = (*genes).try_into().expect("whole genomes");
            // Bred genomes are always in [0, 1]; the simulator takes them as they are.
            self.simulator.evaluate(&Genome(genes), Mode::MapBuilding)
        });
        let mut results = Results::default();
        for e in evaluations {
            results.performance.push(e.performance);
            results.descriptors.extend_from_slice(&e.descriptor);
        }
        results
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hexapod::gaits::ReferenceGait;
    use crate::sim::SimSettings;

    #[test]
    fn rastrigin_peaks_at_the_centre() {
        let task = Rastrigin {
            genome_len: 3,
            descriptor_dim: 2,
        };
        let r = task.evaluate(&[0.5, 0.5, 0.5, 0.0, 1.0, 0.2]);
        assert_eq!(r.performance[0], 0.0);
        assert!(r.performance[1] < -20.0);
        assert_eq!(r.descriptors, vec![0.5, 0.5, 0.0, 1.0]);
    }

    #[test]
    fn a_straight_arm_reaches_its_full_length() {
        let r = PlanarArm { joints: 4 }.evaluate(&[0.5; 4]);
        assert_eq!(r.performance[0], 0.0);
        assert!((r.descriptors[0] - 1.0).abs() < 1e-12 && (r.descriptors[1] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_local_simulator_keeps_genome_order() {
        let sim = Simulator::new(SimSettings {
            duration: 0.5,
            ..SimSettings::default()
        })
        .unwrap();
        let local = LocalSimulator {
            simulator: sim.clone(),
            threads: 2,
        };
        let tripod = ReferenceGait::Tripod.genome();
        let infeasible = [0.9; GENOME_LEN];
        let mut genomes = Vec::new();
        for g in [&infeasible, &tripod.0, &infeasible] {
            genomes.extend_from_slice(g);
        }
        let r = local.evaluate(&genomes);
        let direct = sim.evaluate(&tripod, Mode::MapBuilding);
        assert_eq!(r.performance, vec![0.0, direct.performance, 0.0]);
        assert_eq!(&r.descriptors[6..12], &direct.descriptor);
        assert_eq!(&r.descriptors[..6], &[0.0; 6]);
    }
}
