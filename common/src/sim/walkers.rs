//! Simulators by walk length, built once each: a caller that walks batches of several
//! durations (a worker serving outside batches, the Python package) pays for loading the robot
//! and its hulls once per duration, not per batch.

use super::{SimSettings, Simulator};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The default simulator for every walk length asked for so far.
#[derive(Default)]
pub struct Walkers {
    by_duration: Mutex<HashMap<u64, Arc<Simulator>>>,
}

impl Walkers {
    /// The simulator of walks of `duration` seconds (see [`SimSettings::walking`] for what is
    /// refused).
    pub fn get(&self, duration: f64) -> Result<Arc<Simulator>, String> {
        let mut by_duration = self.by_duration.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(sim) = by_duration.get(&duration.to_bits()) {
            return Ok(sim.clone());
        }
        let settings = SimSettings::walking(duration)?;
        let sim = Arc::new(Simulator::new(settings).map_err(|e| e.to_string())?);
        by_duration.insert(duration.to_bits(), sim.clone());
        Ok(sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_simulator_per_duration() {
        let walkers = Walkers::default();
        let a = walkers.get(2.0).unwrap();
        assert!(Arc::ptr_eq(&a, &walkers.get(2.0).unwrap()));
        assert_eq!(a.settings.duration, 2.0);
        assert_eq!(walkers.get(3.0).unwrap().settings.duration, 3.0);
        assert!(walkers.get(-1.0).unwrap_err().contains("duration"));
    }
}
