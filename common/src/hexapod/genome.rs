//! The 32-gene genome: values in [0, 1] that decode linearly to the gait's physical parameters.
//! Parsing and formatting (comma-separated text and JSON) and validation live here so every
//! entry point (files, flags, the network) rejects a bad genome with the same precise message.

use crate::hexapod::robot::LEG_COUNT;
use std::fmt;

/// Number of genes.
pub const GENOME_LEN: usize = 2 + 5 * LEG_COUNT;

/// A genome as MAP-Elites evolves it: every gene in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Genome(pub [f64; GENOME_LEN]);

/// What a gene means and the physical range it is scaled to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneSpec {
    /// The parameter's symbol in the paper, e.g. "beta_1".
    pub symbol: &'static str,
    /// Its physical unit ("" when dimensionless).
    pub unit: &'static str,
    /// The value a gene of 0 decodes to.
    pub min: f64,
    /// The value a gene of 1 decodes to.
    pub max: f64,
}

const BODY_GENES: [GeneSpec; 2] = [
    GeneSpec {
        symbol: "h",
        unit: "m",
        min: 0.0,
        max: 0.2,
    },
    GeneSpec {
        symbol: "v",
        unit: "m/s",
        min: 0.0,
        max: 0.5,
    },
];
const LEG_GENES: [GeneSpec; 5] = [
    GeneSpec {
        symbol: "r",
        unit: "m",
        min: 0.0,
        max: 0.3,
    },
    GeneSpec {
        symbol: "theta",
        unit: "rad",
        min: -1.745,
        max: 1.745,
    },
    GeneSpec {
        symbol: "s",
        unit: "m",
        min: 0.01,
        max: 0.2,
    },
    GeneSpec {
        symbol: "phi",
        unit: "cycle",
        min: 0.0,
        max: 1.0,
    },
    GeneSpec {
        symbol: "beta",
        unit: "cycle",
        min: 0.0,
        max: 1.0,
    },
];

/// The meaning of gene `index` (0-based) and, for leg genes, the leg number (1-based).
pub fn gene_spec(index: usize) -> (GeneSpec, Option<usize>) {
    match index {
        0 | 1 => (BODY_GENES[index], None),
        _ => (LEG_GENES[(index - 2) % 5], Some((index - 2) / 5 + 1)),
    }
}

/// A human name for gene `index`, e.g. "gene 7 (theta of leg 2)".
pub fn gene_name(index: usize) -> String {
    match gene_spec(index) {
        (spec, None) => format!("gene {index} ({})", spec.symbol),
        (spec, Some(leg)) => format!("gene {index} ({} of leg {leg})", spec.symbol),
    }
}

/// Why text or numbers are not a valid genome.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenomeError {
    /// Too few or too many genes (how many there were).
    #[error("a genome has {GENOME_LEN} genes, found {0}")]
    Length(usize),
    /// A gene's text does not parse.
    #[error("{name} is not a number: {text:?}")]
    NotANumber {
        /// The gene, e.g. "gene 3 (beta_3)".
        name: String,
        /// What was written.
        text: String,
    },
    /// A gene is NaN or infinite.
    #[error("{name} is not finite ({value})")]
    NotFinite {
        /// The gene.
        name: String,
        /// Its value.
        value: f64,
    },
    /// A gene lies outside [0, 1].
    #[error("{name} is {value}, outside [0, 1]")]
    OutOfRange {
        /// The gene.
        name: String,
        /// Its value.
        value: f64,
    },
    /// The JSON form does not parse (the parser's message).
    #[error("genome JSON is malformed: {0}")]
    Json(String),
}

/// One leg's decoded parameters (physical units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegParams {
    /// Leg radius: foot distance from the coxa axis during support, m.
    pub r: f64,
    /// Leg angle relative to the leg's radial direction, rad.
    pub theta: f64,
    /// Step height, m.
    pub s: f64,
    /// Phase offset, fraction of the cycle.
    pub phi: f64,
    /// Duty factor, support share of the cycle.
    pub beta: f64,
}

/// A genome decoded to physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Body height, m.
    pub h: f64,
    /// Body velocity, m/s.
    pub v: f64,
    /// Per-leg parameters, leg 1 first.
    pub legs: [LegParams; LEG_COUNT],
}

impl Genome {
    /// Checks length, finiteness and range, naming the first bad gene.
    pub fn new(genes: &[f64]) -> Result<Genome, GenomeError> {
        let genes: [f64; GENOME_LEN] = genes
            .try_into()
            .map_err(|_| GenomeError::Length(genes.len()))?;
        for (index, &value) in genes.iter().enumerate() {
            if !value.is_finite() {
                return Err(GenomeError::NotFinite {
                    name: gene_name(index),
                    value,
                });
            }
            if !(0.0..=1.0).contains(&value) {
                return Err(GenomeError::OutOfRange {
                    name: gene_name(index),
                    value,
                });
            }
        }
        Ok(Genome(genes))
    }

    /// Parses comma-separated genes (whitespace around values is ignored).
    pub fn parse_csv(text: &str) -> Result<Genome, GenomeError> {
        let fields: Vec<&str> = text.trim().split(',').map(str::trim).collect();
        if fields.len() != GENOME_LEN {
            return Err(GenomeError::Length(fields.len()));
        }
        let mut genes = [0.0; GENOME_LEN];
        for (index, field) in fields.iter().enumerate() {
            genes[index] = field.parse().map_err(|_| GenomeError::NotANumber {
                name: gene_name(index),
                text: field.to_string(),
            })?;
        }
        Genome::new(&genes)
    }

    /// Parses a JSON array of 32 numbers.
    pub fn parse_json(text: &str) -> Result<Genome, GenomeError> {
        let genes: Vec<f64> =
            serde_json::from_str(text).map_err(|e| GenomeError::Json(e.to_string()))?;
        Genome::new(&genes)
    }

    /// Parses either format: JSON when the text starts with `[`, comma-separated otherwise.
    pub fn parse(text: &str) -> Result<Genome, GenomeError> {
        if text.trim_start().starts_with('[') {
            Genome::parse_json(text)
        } else {
            Genome::parse_csv(text)
        }
    }

    /// Comma-separated genes in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        self.0
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(",")
    }

    /// A JSON array of the genes (every f64 round-trips exactly).
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.0.to_vec()).expect("finite floats always serialise")
    }

    /// Scales every gene to its physical range.
    pub fn decode(&self) -> GaitParams {
        let scale = |index: usize| {
            let (spec, _) = gene_spec(index);
            spec.min + self.0[index] * (spec.max - spec.min)
        };
        let legs = std::array::from_fn(|leg| {
            let at = 2 + 5 * leg;
            LegParams {
                r: scale(at),
                theta: scale(at + 1),
                s: scale(at + 2),
                phi: scale(at + 3),
                beta: scale(at + 4),
            }
        });
        GaitParams {
            h: scale(0),
            v: scale(1),
            legs,
        }
    }

    /// The genome whose decoding is `params`; fails when a parameter lies outside its range.
    pub fn encode(params: &GaitParams) -> Result<Genome, GenomeError> {
        let mut physical = vec![params.h, params.v];
        for leg in &params.legs {
            physical.extend([leg.r, leg.theta, leg.s, leg.phi, leg.beta]);
        }
        let genes: Vec<f64> = physical
            .iter()
            .enumerate()
            .map(|(index, &value)| {
                let (spec, _) = gene_spec(index);
                let gene = (value - spec.min) / (spec.max - spec.min);
                // Rounding in the division may step just outside [0, 1] at the range ends.
                if (-1e-12..=1.0 + 1e-12).contains(&gene) {
                    gene.clamp(0.0, 1.0)
                } else {
                    gene
                }
            })
            .collect();
        Genome::new(&genes)
    }
}

impl fmt::Display for Genome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_csv())
    }
}

impl std::str::FromStr for Genome {
    type Err = GenomeError;
    fn from_str(text: &str) -> Result<Genome, GenomeError> {
        Genome::parse(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn gene_names_say_which_leg() {
        assert_eq!(gene_name(0), "gene 0 (h)");
        assert_eq!(gene_name(1), "gene 1 (v)");
        assert_eq!(gene_name(7), "gene 7 (r of leg 2)");
        assert_eq!(gene_name(31), "gene 31 (beta of leg 6)");
    }

    #[test]
    fn validation_names_the_bad_gene() {
        let mut genes = [0.5; GENOME_LEN];
        assert_eq!(Genome::new(&genes[..31]), Err(GenomeError::Length(31)));
        genes[8] = 1.5;
        let err = Genome::new(&genes).unwrap_err();
        assert_eq!(
            err.to_string(),
            "gene 8 (theta of leg 2) is 1.5, outside [0, 1]"
        );
        genes[8] = f64::NAN;
        assert_eq!(
            Genome::new(&genes).unwrap_err().to_string(),
            "gene 8 (theta of leg 2) is not finite (NaN)"
        );
        genes[8] = -0.0;
        assert!(Genome::new(&genes).is_ok());
    }

    #[test]
    fn csv_errors_name_the_field() {
        let mut fields = vec!["0.5".to_string(); GENOME_LEN];
        fields[3] = "half".into();
        let err = Genome::parse_csv(&fields.join(",")).unwrap_err();
        assert_eq!(
            err.to_string(),
            "gene 3 (theta of leg 1) is not a number: \"half\""
        );
        assert_eq!(
            Genome::parse_csv("0.1,0.2").unwrap_err(),
            GenomeError::Length(2)
        );
        assert!(matches!(
            Genome::parse_json("[0.1, oops]"),
            Err(GenomeError::Json(_))
        ));
    }

    proptest! {
        #[test]
        fn text_formats_round_trip_exactly(genes in prop::array::uniform32(0.0f64..=1.0)) {
            let genome = Genome::new(&genes).unwrap();
            prop_assert_eq!(Genome::parse(&genome.to_csv()).unwrap(), genome);
            prop_assert_eq!(Genome::parse(&genome.to_json()).unwrap(), genome);
        }

        #[test]
        fn encode_inverts_decode(genes in prop::array::uniform32(0.0f64..=1.0)) {
            let genome = Genome::new(&genes).unwrap();
            let back = Genome::encode(&genome.decode()).unwrap();
            for (a, b) in back.0.iter().zip(genome.0.iter()) {
                prop_assert!((a - b).abs() < 1e-12);
            }
        }
    }
}
