//! M-BOA's settings: the two named presets (the paper's code and Cully et al. 2015), every
//! parameter of the GP, the acquisition and the stop rule, and why settings cannot work.

use serde::{Deserialize, Serialize};

/// Named settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The code that produced the GECCO 2021 paper's numbers.
    Mailer2021,
    /// The formulation of Cully et al., Nature 2015.
    Cully2015,
}

/// Where the GP places a niche.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GpInputs {
    /// The niche's CVT centroid.
    Centroid,
    /// The elite's measured descriptor.
    Descriptor,
}

/// The exploration bonus added to the prediction when choosing a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Bonus {
    /// kappa times the posterior variance.
    Variance,
    /// kappa times the posterior standard deviation.
    Deviation,
}

/// When the alpha stop test looks at the predictions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopTest {
    /// Before the latest trial is added to the GP (after trial 1 it compares with the raw map).
    BeforeUpdate,
    /// After the latest trial is added.
    AfterUpdate,
}

/// Every M-BOA setting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MboaSettings {
    /// Matern 5/2 length scale on the unit cube.
    pub length_scale: f64,
    /// Matern 5/2 signal variance.
    pub signal_variance: f64,
    /// Variance of the measurement noise.
    pub noise_variance: f64,
    /// Weight of the exploration bonus.
    pub kappa: f64,
    /// Stop when the best trial reaches this share of the best prediction.
    pub alpha: f64,
    /// Which exploration bonus the acquisition adds.
    pub bonus: Bonus,
    /// Which coordinates of an elite the GP works on.
    pub inputs: GpInputs,
    /// Trials at most.
    pub trial_limit: usize,
    /// Which prediction the stop rule compares with.
    pub stop_test: StopTest,
}

impl MboaSettings {
    /// A preset's settings.
    pub fn preset(preset: Preset) -> MboaSettings {
        let common = MboaSettings {
            length_scale: 0.4,
            signal_variance: 1.0,
            noise_variance: 1.0 + 0.001f64.sqrt(),
            kappa: 0.05,
            alpha: 0.9,
            bonus: Bonus::Variance,
            inputs: GpInputs::Centroid,
            trial_limit: 41,
            stop_test: StopTest::BeforeUpdate,
        };
        match preset {
            Preset::Mailer2021 => common,
            Preset::Cully2015 => MboaSettings {
                noise_variance: 0.001,
                bonus: Bonus::Deviation,
                inputs: GpInputs::Descriptor,
                trial_limit: 20,
                stop_test: StopTest::AfterUpdate,
                ..common
            },
        }
    }

    /// Why the settings cannot work, if they cannot.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = [
            ("length scale", self.length_scale),
            ("signal variance", self.signal_variance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(SettingsError::NotPositive { name, value: v });
            }
        }
        for (name, v) in [
            ("noise variance", self.noise_variance),
            ("kappa", self.kappa),
            ("alpha", self.alpha),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SettingsError::Negative { name, value: v });
            }
        }
        if self.trial_limit == 0 {
            return Err(SettingsError::NoTrials);
        }
        Ok(())
    }
}

/// Why M-BOA settings cannot work.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// A scale that must be positive is not.
    #[error("the {name} is {value}: it must be positive")]
    NotPositive {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A weight that must not be negative is.
    #[error("{name} is {value}: it must be a number >= 0")]
    Negative {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// No trial allowed.
    #[error("the trial limit must be at least 1")]
    NoTrials,
}
