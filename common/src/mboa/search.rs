//! The search as a state machine: decide the next trial (or stop, and why), record what it
//! measured, and keep the Gaussian process of the residuals up to date.

use super::gp::{GaussianProcess, GpError, Matern52};
use super::map::AdaptationMap;
use super::settings::{Bonus, GpInputs, MboaSettings, SettingsError, StopTest};
use serde::{Deserialize, Serialize};

/// One trial: which candidate, and what it did on the damaged robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// The candidate index in the adaptation map.
    pub candidate: usize,
    /// Its niche in the map file.
    pub niche: u32,
    /// Measured performance (m per 5-s trial).
    pub measured: f64,
}

/// Why a search ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum StopReason {
    /// The best measurement reached alpha times the best prediction.
    GoodEnough {
        /// The best measurement, m.
        best: f64,
        /// Alpha times the best prediction, m.
        threshold: f64,
    },
    /// The next choice had been tried already.
    AlreadyTried {
        /// The niche chosen again.
        niche: u32,
    },
    /// The trial limit was reached.
    TrialLimit {
        /// The limit.
        limit: usize,
    },
}

impl StopReason {
    /// The reason's name, as its serialised `reason` tag writes it.
    pub fn kind(&self) -> &'static str {
        match self {
            StopReason::GoodEnough { .. } => "good-enough",
            StopReason::AlreadyTried { .. } => "already-tried",
            StopReason::TrialLimit { .. } => "trial-limit",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::GoodEnough { best, threshold } => write!(
                f,
                "the best trial ({best:.4} m) reached alpha x the best prediction ({threshold:.4} m)"
            ),
            StopReason::AlreadyTried { niche } => {
                write!(f, "the next choice, niche {niche}, was already tried")
            }
            StopReason::TrialLimit { limit } => write!(f, "the trial limit ({limit}) was reached"),
        }
    }
}

/// What to do next.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Run this candidate on the robot and record what it did.
    Try(usize),
    /// The search is over, for this reason.
    Stop(StopReason),
}

/// Why a session cannot go on.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum MboaError {
    /// No candidate at all.
    #[error("the map has no elite to adapt with")]
    EmptyMap,
    /// The settings are out of range (which and why).
    #[error("invalid settings: {0}")]
    Settings(#[from] SettingsError),
    /// A measurement for a candidate that does not exist.
    #[error("candidate {0} is not in the map")]
    NoSuchCandidate(usize),
    /// A NaN or infinite measurement.
    #[error("the measurement {0} is not a finite number")]
    NotFinite(f64),
    /// The Gaussian process refused the observation.
    #[error(transparent)]
    Gp(#[from] GpError),
}

/// An adaptation session in progress.
#[derive(Clone, Debug)]
pub struct Mboa<'a> {
    map: &'a AdaptationMap,
    settings: MboaSettings,
    gp: GaussianProcess,
    trials: Vec<Trial>,
    /// The decision for the current trial count, once made (deciding is idempotent).
    decision: Option<Decision>,
}

impl<'a> Mboa<'a> {
    /// A session over `map`.
    pub fn new(map: &'a AdaptationMap, settings: MboaSettings) -> Result<Mboa<'a>, MboaError> {
        settings.validate()?;
        if map.is_empty() {
            return Err(MboaError::EmptyMap);
        }
        let points = match settings.inputs {
            GpInputs::Centroid => map.centroids.clone(),
            GpInputs::Descriptor => map.descriptors.clone(),
        };
        let kernel = Matern52 {
            signal_variance: settings.signal_variance,
            length_scale: settings.length_scale,
        };
        Ok(Mboa {
            map,
            settings,
            gp: GaussianProcess::new(kernel, settings.noise_variance, map.dim, points),
            trials: Vec::new(),
            decision: None,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &MboaSettings {
        &self.settings
    }

    /// The trials so far, in order.
    pub fn trials(&self) -> &[Trial] {
        &self.trials
    }

    /// The current prediction for a candidate: map performance plus the GP's mean (of the
    /// trials the last decision took into account).
    pub fn prediction(&self, candidate: usize) -> f64 {
        self.map.performance[candidate] + self.gp.mean()[candidate]
    }

    /// The best trial so far (the earliest of equals).
    pub fn best(&self) -> Option<&Trial> {
        self.trials
            .iter()
            .fold(None, |best: Option<&Trial>, t| match best {
                Some(b) if b.measured >= t.measured => Some(b),
                _ => Some(t),
            })
    }

    /// Adds the trials not yet in the GP.
    fn update(&mut self) -> Result<(), GpError> {
        for t in &self.trials[self.gp.observations()..] {
            self.gp
                .observe(t.candidate, t.measured - self.map.performance[t.candidate])?;
        }
        Ok(())
    }

    /// The best prediction, and the candidate maximising prediction plus bonus.
    fn scan(&self) -> (f64, usize) {
        let (mut best_prediction, mut choice, mut choice_score) =
            (f64::NEG_INFINITY, 0, f64::NEG_INFINITY);
        let mean = self.gp.mean();
        for (j, (&p, &m)) in self.map.performance.iter().zip(mean).enumerate() {
            let prediction = p + m;
            best_prediction = best_prediction.max(prediction);
            let var = self.gp.variance(j);
            let bonus = match self.settings.bonus {
                Bonus::Variance => var,
                Bonus::Deviation => var.sqrt(),
            };
            let score = prediction + self.settings.kappa * bonus;
            if score > choice_score {
                (choice, choice_score) = (j, score);
            }
        }
        (best_prediction, choice)
    }

    /// The next step: a candidate to try, or the end of the search.
    pub fn decide(&mut self) -> Result<Decision, MboaError> {
        if let Some(d) = &self.decision {
            return Ok(d.clone());
        }
        let decision = self.decide_now()?;
        self.decision = Some(decision.clone());
        Ok(decision)
    }

    fn decide_now(&mut self) -> Result<Decision, MboaError> {
        let Some(best) = self.best().map(|t| t.measured) else {
            let first = argmax(&self.map.performance);
            return Ok(Decision::Try(first));
        };
        if self.settings.stop_test == StopTest::AfterUpdate {
            self.update()?;
        }
        let (best_prediction, choice) = self.scan();
        let threshold = self.settings.alpha * best_prediction;
        if best >= threshold {
            return Ok(Decision::Stop(StopReason::GoodEnough { best, threshold }));
        }
        if self.trials.len() >= self.settings.trial_limit {
            return Ok(Decision::Stop(StopReason::TrialLimit {
                limit: self.settings.trial_limit,
            }));
        }
        // After the update the scan above already saw every trial; before it, scan again.
        let next = match self.settings.stop_test {
            StopTest::AfterUpdate => choice,
            StopTest::BeforeUpdate => {
                self.update()?;
                self.scan().1
            }
        };
        if self.trials.iter().any(|t| t.candidate == next) {
            return Ok(Decision::Stop(StopReason::AlreadyTried {
                niche: self.map.niches[next],
            }));
        }
        Ok(Decision::Try(next))
    }

    /// Records what candidate `candidate` did (m per 5-s trial).
    pub fn record(&mut self, candidate: usize, measured: f64) -> Result<(), MboaError> {
        if candidate >= self.map.len() {
            return Err(MboaError::NoSuchCandidate(candidate));
        }
        if !measured.is_finite() {
            return Err(MboaError::NotFinite(measured));
        }
        self.trials.push(Trial {
            candidate,
            niche: self.map.niches[candidate],
            measured,
        });
        self.decision = None;
        Ok(())
    }
}

/// The first index of the largest value.
fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mboa::driver;
    use crate::mboa::settings::Preset;

    /// The whole search through the driver, each trial measuring `measure()`.
    fn search(
        map: &AdaptationMap,
        settings: MboaSettings,
        mut measure: impl FnMut() -> f64,
    ) -> (Mboa<'_>, StopReason) {
        let mut runner = |_: &driver::TrialView<'_>| Ok(driver::Measurement::Distance(measure()));
        match driver::drive(map, settings, &[], &mut runner, &mut |_| Ok(())).unwrap() {
            (m, driver::Ending::Finished(reason)) => (m, reason),
            (_, driver::Ending::Quit) => panic!("this runner never quits"),
        }
    }

    /// A 2-D map: niche 10 at (0.1, 0.1) with 1.0, niche 11 right beside it with 0.95, niche
    /// 12 far away with 0.5 (descriptors equal centroids).
    fn small_map() -> AdaptationMap {
        let mut map = AdaptationMap::new(2, 1);
        for (niche, perf, x) in [
            (10, 1.0, [0.1, 0.1]),
            (11, 0.95, [0.15, 0.1]),
            (12, 0.5, [0.9, 0.9]),
        ] {
            map.push(niche, perf, &x, &x, &[perf]);
        }
        map
    }

    fn mailer() -> MboaSettings {
        MboaSettings::preset(Preset::Mailer2021)
    }

    #[test]
    fn the_presets_are_as_specified() {
        let m = mailer();
        assert_eq!(
            (m.length_scale, m.kappa, m.alpha, m.trial_limit),
            (0.4, 0.05, 0.9, 41)
        );
        assert!((m.noise_variance - 1.0316).abs() < 1e-4);
        assert_eq!(
            (m.bonus, m.inputs, m.stop_test),
            (Bonus::Variance, GpInputs::Centroid, StopTest::BeforeUpdate)
        );
        let c = MboaSettings::preset(Preset::Cully2015);
        assert_eq!((c.noise_variance, c.trial_limit), (0.001, 20));
        assert_eq!(
            (c.bonus, c.inputs, c.stop_test),
            (
                Bonus::Deviation,
                GpInputs::Descriptor,
                StopTest::AfterUpdate
            )
        );
        let bad = MboaSettings {
            length_scale: 0.0,
            ..m
        };
        assert_eq!(
            Mboa::new(&small_map(), bad).unwrap_err(),
            MboaError::Settings(SettingsError::NotPositive {
                name: "length scale",
                value: 0.0
            })
        );
        assert_eq!(
            Mboa::new(&AdaptationMap::new(2, 1), m).unwrap_err(),
            MboaError::EmptyMap
        );
    }

    #[test]
    fn the_first_trial_is_the_best_niche_and_a_match_stops_at_once() {
        let map = small_map();
        let mut s = Mboa::new(&map, mailer()).unwrap();
        assert_eq!(s.decide().unwrap(), Decision::Try(0));
        s.record(0, 0.95).unwrap();
        // 0.95 >= 0.9 x the raw map's best 1.0.
        assert_eq!(
            s.decide().unwrap(),
            Decision::Stop(StopReason::GoodEnough {
                best: 0.95,
                threshold: 0.9
            })
        );
    }

    #[test]
    fn a_stop_reason_names_itself_as_its_serialised_tag() {
        for reason in [
            StopReason::GoodEnough {
                best: 1.0,
                threshold: 0.9,
            },
            StopReason::AlreadyTried { niche: 3 },
            StopReason::TrialLimit { limit: 5 },
        ] {
            let json = serde_json::to_value(&reason).unwrap();
            assert_eq!(json["reason"], reason.kind());
        }
    }

    #[test]
    fn the_stop_test_orderings_differ_as_specified() {
        let map = small_map();
        // Trial 1 disappoints: 0.85 where the map says 1.0.
        // mailer2021 tests against the raw map (0.85 < 0.9), updates, and its next choice (the
        // same niche, whose variance bonus still leads) was tried: it stops for that reason.
        let (m, reason) = search(&map, mailer(), || 0.85);
        assert_eq!(reason, StopReason::AlreadyTried { niche: 10 });
        assert_eq!(m.trials().len(), 1);
        // cully2015 tests after the update: the neighbour's prediction fell with it, the best
        // prediction is about 0.85, and 0.85 clears 0.9 x that.
        let (_, reason) = search(&map, MboaSettings::preset(Preset::Cully2015), || 0.85);
        let StopReason::GoodEnough { best, threshold } = reason else {
            panic!("expected the alpha stop, got {reason:?}");
        };
        assert_eq!(best, 0.85);
        assert!(threshold < 0.85 && threshold > 0.7, "{threshold}");
    }

    #[test]
    fn the_trial_limit_ends_a_hopeless_search_and_the_best_trial_is_reported() {
        // A line of 20 niches; the damaged robot does nothing except at the third trial.
        let mut map = AdaptationMap::new(1, 1);
        for i in 0..20 {
            let x = [i as f64 / 19.0];
            map.push(i, 1.0 - i as f64 * 0.01, &x, &x, &[0.0]);
        }
        let settings = MboaSettings {
            trial_limit: 5,
            noise_variance: 0.001,
            // Niches too far apart to inform each other: each trial rules out only itself.
            length_scale: 0.01,
            ..mailer()
        };
        let mut n = 0;
        let (mut s, reason) = search(&map, settings, || {
            n += 1;
            if n == 3 {
                0.2
            } else {
                0.0
            }
        });
        assert_eq!(reason, StopReason::TrialLimit { limit: 5 });
        assert_eq!(s.trials().len(), 5);
        let best = s.best().unwrap();
        assert_eq!(
            (best.measured, best.candidate),
            (0.2, s.trials()[2].candidate)
        );
        // The trials walk down the map's ranking, and deciding twice gives the same answer.
        let niches: Vec<u32> = s.trials().iter().map(|t| t.niche).collect();
        assert_eq!(niches, vec![0, 1, 2, 3, 4]);
        assert_eq!(s.decide().unwrap(), s.decide().unwrap());
    }

    #[test]
    fn bad_measurements_are_refused() {
        let map = small_map();
        let mut s = Mboa::new(&map, mailer()).unwrap();
        assert!(matches!(
            s.record(0, f64::INFINITY),
            Err(MboaError::NotFinite(_))
        ));
        assert_eq!(s.record(7, 1.0), Err(MboaError::NoSuchCandidate(7)));
        assert!(s.trials().is_empty());
    }
}
