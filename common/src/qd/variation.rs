//! Variation operators that turn parents into a child genome in [0, 1]^n: bounded SBX (the
//! paper's operator), Iso+LineDD, and polynomial mutation. Chosen by configuration.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A variation operator and its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "operator", rename_all = "kebab-case")]
pub enum Variation {
    /// Bounded simulated binary crossover of two parents, applied to every gene, no mutation.
    Sbx {
        /// Distribution index: larger keeps children closer to their parents.
        eta: f64,
    },
    /// Gaussian noise plus a step along the line between two parents (Vassiliades & Mouret 2018).
    IsoLineDd {
        /// Standard deviation of the isotropic noise.
        iso_sigma: f64,
        /// Standard deviation of the step along the parents' line.
        line_sigma: f64,
    },
    /// Bounded polynomial mutation of the first parent.
    Polynomial {
        /// Distribution index of the mutation.
        eta_m: f64,
    },
}

impl Default for Variation {
    /// The paper's operator: SBX with distribution index 10.
    fn default() -> Variation {
        Variation::Sbx { eta: 10.0 }
    }
}

impl Variation {
    /// Iso+LineDD with the usual settings (0.01, 0.2).
    pub const ISO_LINE_DD: Variation = Variation::IsoLineDd {
        iso_sigma: 0.01,
        line_sigma: 0.2,
    };
    /// Polynomial mutation with eta_m = 5.
    pub const POLYNOMIAL: Variation = Variation::Polynomial { eta_m: 5.0 };

    /// Fills `children` (flat, `genes` each) with children of two parents drawn uniformly
    /// from `count` candidates, `parent(i)` being candidate `i`: the engine's breeding, and a
    /// map's offspring for tools that study them.
    pub fn breed_into<'a>(
        &self,
        children: &mut [f64],
        genes: usize,
        count: usize,
        parent: impl Fn(usize) -> &'a [f64],
        rng: &mut impl Rng,
    ) {
        for child in children.chunks_mut(genes) {
            let a = rng.random_range(0..count);
            let b = rng.random_range(0..count);
            self.apply(parent(a), parent(b), child, rng);
        }
    }

    /// `count` children (flat) of `parents`, all of one length, bred as the engine breeds
    /// them from a generator seeded with `seed`: what a map's next generation looks like.
    pub fn offspring(&self, parents: &[&[f64]], count: usize, seed: u64) -> Vec<f64> {
        let genes = parents.first().map_or(0, |p| p.len());
        let mut children = vec![0.0; count * genes];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.breed_into(
            &mut children,
            genes,
            parents.len(),
            |i| parents[i],
            &mut rng,
        );
        children
    }

    /// Writes the child of `x` and `y` into `child`.
    pub fn apply(&self, x: &[f64], y: &[f64], child: &mut [f64], rng: &mut impl Rng) {
        match *self {
            Variation::Sbx { eta } => sbx(x, y, eta, child, rng),
            Variation::IsoLineDd {
                iso_sigma,
                line_sigma,
            } => {
                let line = line_sigma * standard_normal(rng);
                for i in 0..x.len() {
                    let iso = iso_sigma * standard_normal(rng);
                    child[i] = (x[i] + iso + line * (y[i] - x[i])).clamp(0.0, 1.0);
                }
            }
            Variation::Polynomial { eta_m } => {
                let power = 1.0 / (eta_m + 1.0);
                for i in 0..x.len() {
                    let r: f64 = rng.random();
                    let delta = if r < 0.5 {
                        (2.0 * r).powf(power) - 1.0
                    } else {
                        1.0 - (2.0 * (1.0 - r)).powf(power)
                    };
                    child[i] = (x[i] + delta).clamp(0.0, 1.0);
                }
            }
        }
    }
}

/// Bounded SBX on [0, 1]: per gene, parents closer than 1e-15 pass gene 1 on; otherwise one
/// uniform number spreads the two children c1 <= c2 about the parents, each bounded by its side of
/// the range, and a second picks c2 with probability 0.5 (else c1). Both numbers are drawn for
/// every gene, so the generator advances the same way whatever the parents.
///
/// Written without data-dependent branches (the pick, the parents' order and the side of the
/// spread distribution are coin flips a processor cannot predict), with the same arithmetic, in
/// the same order, as the branching form, and [`LANES`] genes at a time: the divisions and the
/// integer power of a block are computed side by side in vector registers, and only the
/// fractional power is a call per gene.
fn sbx(x: &[f64], y: &[f64], eta: f64, child: &mut [f64], rng: &mut impl Rng) {
    let exponent = 1.0 / (eta + 1.0);
    // beta^-(eta + 1) is an integer power for the usual integer eta.
    let integral = (eta + 1.0).fract() == 0.0 && eta + 1.0 <= i32::MAX as f64;
    let genes = x
        .chunks(LANES)
        .zip(y.chunks(LANES))
        .zip(child.chunks_mut(LANES));
    for ((x, y), child) in genes {
        let n = x.len();
        // Lanes past the genome's end compute a harmless gene (parents 0 and 1) and are dropped.
        let (mut u, mut pick, mut lo, mut hi) =
            ([0.5; LANES], [0.0; LANES], [0.0; LANES], [1.0; LANES]);
        for i in 0..n {
            u[i] = rng.random();
            pick[i] = rng.random();
            lo[i] = x[i].min(y[i]);
            hi[i] = x[i].max(y[i]);
        }
        let mut beta = [0.0; LANES];
        for i in 0..LANES {
            // Only the child that is picked is computed: c2 (above) with probability 0.5, else c1.
            let room = if pick[i] <= 0.5 { 1.0 - hi[i] } else { lo[i] };
            beta[i] = 1.0 + 2.0 * room / (hi[i] - lo[i]);
        }
        let decay = if integral {
            powi_lanes(beta, -(eta as i32 + 1))
        } else {
            beta.map(|b| b.powf(-(eta + 1.0)))
        };
        let mut base = [0.0; LANES];
        for i in 0..LANES {
            let alpha = 2.0 - decay[i];
            let inner = u[i] * alpha;
            base[i] = if u[i] <= 1.0 / alpha {
                inner
            } else {
                1.0 / (2.0 - inner)
            };
        }
        for i in 0..n {
            let spread = base[i].powf(exponent) * (hi[i] - lo[i]);
            let c = 0.5 * (lo[i] + hi[i] + if pick[i] <= 0.5 { spread } else { -spread });
            child[i] = if (x[i] - y[i]).abs() <= 1e-15 {
                x[i]
            } else {
                c.clamp(0.0, 1.0)
            };
        }
    }
}

/// Genes of an SBX block.
const LANES: usize = 8;

/// Every lane of `a` to the integer power `n` by repeated squaring, multiplying in the order the
/// compiler's runtime (`__powidf2`, which `f64::powi` calls) does, so the values are the same,
/// without the call.
#[inline]
fn powi_lanes(mut a: [f64; LANES], n: i32) -> [f64; LANES] {
    let mut b = n;
    let mut r = [1.0; LANES];
    loop {
        if b & 1 != 0 {
            for (r, a) in r.iter_mut().zip(&a) {
                *r *= a;
            }
        }
        b /= 2;
        if b == 0 {
            break;
        }
        for a in &mut a {
            *a *= *a;
        }
    }
    if n < 0 {
        r.map(|r| 1.0 / r)
    } else {
        r
    }
}

/// A standard normal draw by the Box-Muller transform (deterministic given the generator).
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: the logarithm stays finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::Rng;

    proptest! {
        #[test]
        fn every_operator_stays_inside_the_unit_cube(
            x in prop::array::uniform8(0.0f64..=1.0), y in prop::array::uniform8(0.0f64..=1.0), seed in any::<u64>()
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for op in [Variation::default(), Variation::ISO_LINE_DD, Variation::POLYNOMIAL] {
                let mut child = [0.0; 8];
                op.apply(&x, &y, &mut child, &mut rng);
                prop_assert!(child.iter().all(|c| (0.0..=1.0).contains(c)), "{:?}: {:?}", op, child);
            }
        }
    }

    #[test]
    fn offspring_are_bred_from_parents_drawn_as_the_engine_draws_them() {
        let parents: Vec<Vec<f64>> = (0..5)
            .map(|p| (0..4).map(|g| (p * 4 + g) as f64 / 20.0).collect())
            .collect();
        let candidates: Vec<&[f64]> = parents.iter().map(Vec::as_slice).collect();
        let children = Variation::default().offspring(&candidates, 30, 7);
        assert_eq!(children.len(), 30 * 4);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for child in children.chunks(4) {
            let (a, b) = (rng.random_range(0..5), rng.random_range(0..5));
            let mut expected = [0.0; 4];
            Variation::default().apply(&parents[a], &parents[b], &mut expected, &mut rng);
            assert_eq!(child, expected);
        }
    }

    #[test]
    fn powi_lanes_gives_what_f64_powi_gives() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..2_000 {
            let a: [f64; LANES] = std::array::from_fn(|_| 1.0 + 40.0 * rng.random::<f64>());
            for n in [-21, -11, -6, -1, 0, 1, 2, 7, 11] {
                let expected = a.map(|a| a.powi(n).to_bits());
                assert_eq!(powi_lanes(a, n).map(f64::to_bits), expected, "{a:?}^{n}");
            }
        }
    }

    /// SBX as the operator is usually written (both children, then a pick), with f64::powi for an
    /// integer eta + 1.
    fn textbook_sbx(x: &[f64], y: &[f64], eta: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let spread = |u: f64, beta: f64| {
            let decay = if (eta + 1.0).fract() == 0.0 {
                beta.powi(-(eta as i32 + 1))
            } else {
                beta.powf(-(eta + 1.0))
            };
            let alpha = 2.0 - decay;
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (eta + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
            }
        };
        x.iter()
            .zip(y)
            .map(|(&a, &b)| {
                let (u, pick): (f64, f64) = (rng.random(), rng.random());
                if (a - b).abs() <= 1e-15 {
                    return a;
                }
                let (x1, x2) = if a < b { (a, b) } else { (b, a) };
                let c1 = 0.5 * (x1 + x2 - spread(u, 1.0 + 2.0 * x1 / (x2 - x1)) * (x2 - x1));
                let c2 =
                    0.5 * (x1 + x2 + spread(u, 1.0 + 2.0 * (1.0 - x2) / (x2 - x1)) * (x2 - x1));
                if pick <= 0.5 {
                    c2.clamp(0.0, 1.0)
                } else {
                    c1.clamp(0.0, 1.0)
                }
            })
            .collect()
    }

    #[test]
    fn sbx_is_the_textbook_operator_bit_for_bit() {
        let mut parents = ChaCha8Rng::seed_from_u64(10);
        // Genomes of whole blocks of lanes and of parts of one, integer and fractional eta.
        for (eta, genes) in [(10.0, 32), (2.0, 10), (20.0, 3), (2.5, 13)] {
            let (mut a, mut b) = (ChaCha8Rng::seed_from_u64(11), ChaCha8Rng::seed_from_u64(11));
            for _ in 0..2000 {
                let x: Vec<f64> = (0..genes).map(|_| parents.random()).collect();
                let mut y: Vec<f64> = (0..genes).map(|_| parents.random()).collect();
                y[0] = x[0]; // a shared gene
                y[1] = if x[1] < 0.5 { 0.0 } else { 1.0 }; // a parent on the bound
                let mut child = vec![0.0; genes];
                Variation::Sbx { eta }.apply(&x, &y, &mut child, &mut a);
                let expected = textbook_sbx(&x, &y, eta, &mut b);
                let bits = |v: &[f64]| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&child), bits(&expected), "eta {eta}");
            }
        }
    }

    #[test]
    fn sbx_copies_genes_the_parents_share() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (x, y) = ([0.3, 0.7, 0.2], [0.3, 0.1, 0.2 + 1e-16]);
        let mut child = [0.0; 3];
        Variation::default().apply(&x, &y, &mut child, &mut rng);
        assert_eq!((child[0], child[2]), (0.3, 0.2));
    }

    #[test]
    fn sbx_matches_the_operators_known_statistics() {
        // Far from the bounds SBX is symmetric about the parents' mid-point, and the spread
        // factor beta_q = |c2 - c1| / |x - y| has P(beta_q <= 1) = 1/2 (its distribution is
        // 0.5 (eta + 1) beta^eta on [0, 1]): half the children land between the parents.
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let (x, y) = ([0.45], [0.55]);
        let n = 200_000;
        let (mut sum, mut inside, mut central) = (0.0, 0, 0);
        let mut child = [0.0];
        for _ in 0..n {
            Variation::default().apply(&x, &y, &mut child, &mut rng);
            sum += child[0];
            inside += (0.45..=0.55).contains(&child[0]) as usize;
            central += ((child[0] - 0.5).abs() <= 0.045) as usize;
        }
        let mean = sum / n as f64;
        assert!((mean - 0.5).abs() < 1e-3, "mean {mean}");
        let share = inside as f64 / n as f64;
        assert!(
            (share - 0.5).abs() < 0.01,
            "share between the parents {share}"
        );
        // P(beta_q <= b) = 0.5 b^(eta + 1) for b <= 1: with b = 0.9, 0.5 * 0.9^11 = 0.1569.
        let central = central as f64 / n as f64;
        assert!(
            (central - 0.5 * 0.9f64.powi(11)).abs() < 0.005,
            "central share {central}"
        );
    }

    #[test]
    fn sbx_respects_the_bounds_near_an_edge() {
        // Parents 0.01 and 0.2: the lower child falls below 0.01 when u > 1/alpha, with
        // alpha = 2 - beta^-(eta+1), beta = 1 + 2 * 0.01 / 0.19; it is picked half the time.
        let beta: f64 = 1.0 + 2.0 * 0.01 / 0.19;
        let expected = 0.5 * (1.0 - 1.0 / (2.0 - beta.powf(-11.0)));
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut child = [0.0];
        let (n, mut below) = (100_000, 0);
        for _ in 0..n {
            Variation::default().apply(&[0.01], &[0.2], &mut child, &mut rng);
            assert!(child[0] >= 0.0);
            below += (child[0] < 0.01) as usize;
        }
        let share = below as f64 / n as f64;
        assert!(
            (share - expected).abs() < 0.005,
            "share {share}, expected {expected}"
        );
    }

    #[test]
    fn box_muller_is_standard_normal() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let draws: Vec<f64> = (0..200_000).map(|_| standard_normal(&mut rng)).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
    }
}
