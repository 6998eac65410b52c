//! M-BOA decision benchmark: milliseconds per trial decision (GP update plus the scan of every
//! niche for the next trial) on maps of 20,000 and 40,000 niches, over 41 trials, for both
//! presets. The maps are synthetic (uniform 6-D centroids and descriptors, random performances):
//! the cost depends only on the number of niches and trials. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench mboa`

use gaitmap_common::mboa::{AdaptationMap, Decision, Mboa, MboaSettings, Preset};
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn synthetic_map(niches: usize, rng: &mut rand_chacha::ChaCha8Rng) -> AdaptationMap {
    let mut map = AdaptationMap::new(6, 32);
    for niche in 0..niches {
        let centroid: Vec<f64> = (0..6).map(|_| rng.random()).collect();
        let descriptor: Vec<f64> = (0..6).map(|_| rng.random()).collect();
        let genome: Vec<f64> = (0..32).map(|_| rng.random()).collect();
        map.push(
            niche as u32,
            rng.random::<f64>() * 1.5,
            &centroid,
            &descriptor,
            &genome,
        );
    }
    map
}

fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for niches in [20_000usize, 40_000] {
        let map = synthetic_map(niches, &mut rng);
        for preset in [Preset::Mailer2021, Preset::Cully2015] {
            // No early stop: alpha out of reach and 41 trials, so every decision is timed.
            let settings = MboaSettings {
                alpha: 100.0,
                trial_limit: 41,
                ..MboaSettings::preset(preset)
            };
            let mut session = Mboa::new(&map, settings).expect("a valid session");
            let (mut times, mut stop) = (Vec::new(), None);
            while stop.is_none() {
                let start = Instant::now();
                let decision = session.decide().expect("decides");
                times.push(start.elapsed().as_secs_f64() * 1e3);
                match decision {
                    Decision::Try(c) => {
                        let measured = map.performance[c] * rng.random_range(0.0..0.6);
                        session.record(c, measured).expect("records");
                    }
                    Decision::Stop(reason) => stop = Some(reason),
                }
            }
            let mean = times.iter().sum::<f64>() / times.len() as f64;
            let max = times.iter().cloned().fold(0.0, f64::max);
            println!(
                "mboa: {niches} niches, {preset:?}: {} decisions, {mean:.2} ms mean, {max:.2} ms max \
                 per decision (one core); stopped: {}",
                times.len(),
                stop.expect("stopped")
            );
        }
    }
}
