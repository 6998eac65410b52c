//! A Gaussian process over a fixed set of candidate points (the niches of a map), updated one
//! observation at a time. M-BOA asks for the posterior mean and variance at every niche after
//! every trial, so the posterior is kept for all candidates and each new observation costs
//! O(candidates x observations), with no refit:
//!
//! with K + noise I = L L^T (Cholesky), v_j = L^-1 k(X, x_j) and w = L^-1 y,
//! mean(x_j) = v_j . w and var(x_j) = k(0) - |v_j|^2.
//! A new observation appends one row to L, one entry to every v_j and one entry to w; nothing
//! earlier changes, so mean and variance are updated in place.

/// The Matern 5/2 covariance with a signal variance and a length scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matern52 {
    /// The covariance of a point with itself.
    pub signal_variance: f64,
    /// The distance over which correlation fades.
    pub length_scale: f64,
}

impl Matern52 {
    /// The covariance of two points at Euclidean distance `r`.
    pub fn at_distance(&self, r: f64) -> f64 {
        let s = 5f64.sqrt() * r / self.length_scale;
        self.signal_variance * (1.0 + s + s * s / 3.0) * (-s).exp()
    }

    /// The covariance of points `a` and `b`.
    pub fn between(&self, a: &[f64], b: &[f64]) -> f64 {
        let r2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        self.at_distance(r2.sqrt())
    }
}

/// Why an observation could not be added.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum GpError {
    /// The candidate index, and how many candidates there are.
    #[error("candidate {0} does not exist (there are {1})")]
    NoSuchCandidate(usize, usize),
    /// The observation was NaN or infinite.
    #[error("the observed value {0} is not finite")]
    NotFinite(f64),
    /// The Cholesky update failed.
    #[error("the covariance matrix is not positive definite (noise variance too small for repeated points?)")]
    NotPositiveDefinite,
}

/// A zero-mean GP posterior over `n` candidates, conditioned on observations at some of them.
#[derive(Clone, Debug)]
pub struct GaussianProcess {
    kernel: Matern52,
    noise_variance: f64,
    dim: usize,
    /// Flat candidate coordinates, `dim` each.
    points: Vec<f64>,
    /// Observed candidates and values, in the order they came.
    observed: Vec<usize>,
    values: Vec<f64>,
    /// The Cholesky factor's rows (row t has t + 1 entries).
    chol: Vec<Vec<f64>>,
    /// L^-1 y.
    w: Vec<f64>,
    /// Column-major by observation: `v[t * n + j]` is entry t of v_j.
    v: Vec<f64>,
    mean: Vec<f64>,
    variance: Vec<f64>,
}

impl GaussianProcess {
    /// The prior over candidates at `points` (flat, `dim` values each).
    pub fn new(kernel: Matern52, noise_variance: f64, dim: usize, points: Vec<f64>) -> Self {
        let n = points.len() / dim.max(1);
        GaussianProcess {
            kernel,
            noise_variance,
            dim,
            points,
            observed: Vec::new(),
            values: Vec::new(),
            chol: Vec::new(),
            w: Vec::new(),
            v: Vec::new(),
            mean: vec![0.0; n],
            variance: vec![kernel.signal_variance; n],
        }
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// Whether there are no candidates.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    fn point(&self, j: usize) -> &[f64] {
        &self.points[j * self.dim..(j + 1) * self.dim]
    }

    /// Conditions on `value` observed at candidate `candidate` (with the noise variance).
    pub fn observe(&mut self, candidate: usize, value: f64) -> Result<(), GpError> {
        let n = self.len();
        if candidate >= n {
            return Err(GpError::NoSuchCandidate(candidate, n));
        }
        if !value.is_finite() {
            return Err(GpError::NotFinite(value));
        }
        let t = self.observed.len();
        let x = self.point(candidate).to_vec();
        // The new row of L: solve L_t l = k(X_t, x), then the diagonal.
        let mut row = Vec::with_capacity(t + 1);
        for (i, &o) in self.observed.iter().enumerate() {
            let k = self.kernel.between(self.point(o), &x);
            let dot: f64 = self.chol[i].iter().zip(&row).map(|(a, b)| a * b).sum();
            row.push((k - dot) / self.chol[i][i]);
        }
        let diag2 = self.kernel.signal_variance + self.noise_variance
            - row.iter().map(|l| l * l).sum::<f64>();
        if diag2.is_nan() || diag2 <= 0.0 {
            return Err(GpError::NotPositiveDefinite);
        }
        let diag = diag2.sqrt();
        let w_t = (value - row.iter().zip(&self.w).map(|(l, w)| l * w).sum::<f64>()) / diag;
        // Entry t of every v_j, then the in-place posterior update.
        self.v.resize((t + 1) * n, 0.0);
        let (earlier, newest) = self.v.split_at_mut(t * n);
        for (j, v_tj) in newest.iter_mut().enumerate() {
            let p = &self.points[j * self.dim..(j + 1) * self.dim];
            let mut k = self.kernel.between(p, &x);
            for (s, l) in row.iter().enumerate() {
                k -= l * earlier[s * n + j];
            }
            *v_tj = k / diag;
            self.mean[j] += *v_tj * w_t;
            self.variance[j] -= *v_tj * *v_tj;
        }
        row.push(diag);
        self.chol.push(row);
        self.w.push(w_t);
        self.observed.push(candidate);
        self.values.push(value);
        Ok(())
    }

    /// Posterior means, one per candidate.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Posterior variances, one per candidate (clamped at 0 against rounding).
    pub fn variance(&self, j: usize) -> f64 {
        self.variance[j].max(0.0)
    }

    /// Observations so far.
    pub fn observations(&self) -> usize {
        self.observed.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rapier3d::na::{DMatrix, DVector};

    const KERNEL: Matern52 = Matern52 {
        signal_variance: 1.0,
        length_scale: 0.4,
    };

    #[test]
    fn matern_5_2_values() {
        assert_eq!(KERNEL.at_distance(0.0), 1.0);
        // r = rho: (1 + sqrt5 + 5/3) e^-sqrt5.
        let expected = (1.0 + 5f64.sqrt() + 5.0 / 3.0) * (-(5f64.sqrt())).exp();
        assert!((KERNEL.at_distance(0.4) - expected).abs() < 1e-15);
        assert!((KERNEL.between(&[0.0, 0.0], &[0.24, 0.32]) - expected).abs() < 1e-15);
    }

    #[test]
    fn one_observation_matches_the_closed_form() {
        let points = vec![0.0, 0.0, 0.3, 0.4, 1.0, 1.0];
        let mut gp = GaussianProcess::new(KERNEL, 0.5, 2, points);
        gp.observe(0, 2.0).unwrap();
        // mean = k / (1 + noise) * y, var = 1 - k^2 / (1 + noise).
        for (j, r) in [(0usize, 0.0f64), (1, 0.5), (2, 2f64.sqrt())] {
            let k = KERNEL.at_distance(r);
            assert!((gp.mean()[j] - k / 1.5 * 2.0).abs() < 1e-12, "mean {j}");
            assert!(
                (gp.variance(j) - (1.0 - k * k / 1.5)).abs() < 1e-12,
                "var {j}"
            );
        }
    }

    #[test]
    fn two_observations_match_the_2x2_inverse() {
        let points = vec![0.1, 0.2, 0.5, 0.6, 0.3, 0.3];
        let noise = 0.001;
        let mut gp = GaussianProcess::new(KERNEL, noise, 2, points.clone());
        gp.observe(0, 1.0).unwrap();
        gp.observe(1, -0.5).unwrap();
        let k12 = KERNEL.between(&points[0..2], &points[2..4]);
        let (a, b) = (1.0 + noise, k12);
        let det = a * a - b * b;
        let inv = [[a / det, -b / det], [-b / det, a / det]];
        let ks = [
            KERNEL.between(&points[4..6], &points[0..2]),
            KERNEL.between(&points[4..6], &points[2..4]),
        ];
        let y = [1.0, -0.5];
        let alpha = [
            inv[0][0] * y[0] + inv[0][1] * y[1],
            inv[1][0] * y[0] + inv[1][1] * y[1],
        ];
        let mean = ks[0] * alpha[0] + ks[1] * alpha[1];
        let quad = ks[0] * (inv[0][0] * ks[0] + inv[0][1] * ks[1])
            + ks[1] * (inv[1][0] * ks[0] + inv[1][1] * ks[1]);
        assert!((gp.mean()[2] - mean).abs() < 1e-12);
        assert!((gp.variance(2) - (1.0 - quad)).abs() < 1e-12);
    }

    #[test]
    fn incremental_updates_equal_a_full_solve() {
        let (n, dim, noise) = (60usize, 6usize, 1.0316);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12345);
        let mut next = || rng.random::<f64>();
        let points: Vec<f64> = (0..n * dim).map(|_| next()).collect();
        let mut gp = GaussianProcess::new(KERNEL, noise, dim, points.clone());
        let observed: Vec<usize> = (0..12).map(|i| (i * 7) % n).collect();
        let values: Vec<f64> = observed.iter().map(|_| next() - 0.5).collect();
        for (&o, &y) in observed.iter().zip(&values) {
            gp.observe(o, y).unwrap();
        }
        let p = |j: usize| &points[j * dim..(j + 1) * dim];
        let t = observed.len();
        let k = DMatrix::from_fn(t, t, |a, b| {
            KERNEL.between(p(observed[a]), p(observed[b])) + if a == b { noise } else { 0.0 }
        });
        let inv = k.try_inverse().unwrap();
        let y = DVector::from_column_slice(&values);
        for j in 0..n {
            let ks = DVector::from_fn(t, |a, _| KERNEL.between(p(observed[a]), p(j)));
            let mean = (ks.transpose() * &inv * &y)[0];
            let var = 1.0 - (ks.transpose() * &inv * &ks)[0];
            assert!((gp.mean()[j] - mean).abs() < 1e-10, "mean at {j}");
            assert!((gp.variance(j) - var).abs() < 1e-10, "variance at {j}");
        }
    }

    #[test]
    fn bad_observations_are_refused() {
        let mut gp = GaussianProcess::new(KERNEL, 0.0, 1, vec![0.0, 1.0]);
        assert_eq!(gp.observe(5, 1.0), Err(GpError::NoSuchCandidate(5, 2)));
        assert!(matches!(gp.observe(0, f64::NAN), Err(GpError::NotFinite(v)) if v.is_nan()));
        gp.observe(0, 1.0).unwrap();
        assert_eq!(gp.observe(0, 1.0), Err(GpError::NotPositiveDefinite));
    }
}
