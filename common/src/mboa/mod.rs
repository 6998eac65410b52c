//! M-BOA, map-based Bayesian optimisation: find a gait that works on a damaged robot in a few
//! trials, using a behaviour-performance map as the prior. The prediction for niche j is the
//! map's performance plus a Gaussian-process correction fitted to the residuals (measured minus
//! map performance) of the trials so far. Trial 1 is the map's best niche; later trials maximise
//! prediction plus an exploration bonus; the search stops when the best measurement reaches
//! alpha times the best prediction, when the next choice was already tried, or at the trial
//! limit.
//!
//! [`Mboa`] is a state machine (decide, then record a measurement), so the same code drives a
//! simulated robot, a person with a tape measure, and a session replayed from its log.

pub mod driver;
pub mod gp;
pub mod map;
pub mod search;
pub mod settings;

pub use map::AdaptationMap;
pub use search::{Decision, Mboa, MboaError, StopReason, Trial};
pub use settings::{Bonus, GpInputs, MboaSettings, Preset, SettingsError, StopTest};
